"""Shared meshes (built once per session) and the paper's Table parameters."""

import functools

import pytest

import activeshell as ash

PAPER = ash.Material(viscosity=1.0, depolymerization=4.0, polymerization=0.08)


@functools.cache
def sphere_mesh(h: float, radius: float = 1.0):
    return ash.sphere(radius=radius, h=h)


@functools.cache
def eighth_mesh(h: float, radius: float = 1.0):
    return ash.eighth_sphere(radius=radius, h=h)


@pytest.fixture(scope="session")
def paper_material():
    return PAPER
