"""A simulation built from a configuration: initial state, stepping, a run directory.

    sim = Simulation.from_file("examples/hypo_osmotic.toml", ["time.t_end=1"])
    summary = sim.run("runs/hypo")

The step itself is :class:`activeshell.solver.evolution.Evolution`; this module wires the
configuration to it and records every step.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from activeshell.activity import make_activity
from activeshell.analysis.shape import furrow_measures
from activeshell.errors import ParameterError, RunDirectoryError
from activeshell.geometry import eighth_sphere, ellipsoid, load_mesh, sphere
from activeshell.geometry.generate import flat_patch
from activeshell.geometry.measures import surface_centroid
from activeshell.geometry.normals import nodal_normals
from activeshell.geometry.remesh import curvature_sizes, element_quality, remesh
from activeshell.geometry.symmetry import SymmetryPlane
from activeshell.io.config import Config, load_config
from activeshell.io.formula import Formula
from activeshell.io.run import RunDirectory, load_checkpoint, read_manifest
from activeshell.model.operator import ACTIVE_TERMS
from activeshell.model.parameters import Material, Terms
from activeshell.solver.evolution import Evolution, State, StepRecord, TimeControl
from activeshell.solver.step import ShellSolver
from activeshell.solver.volume import make_volume_program

Callback = Callable[[StepRecord, dict], None]


@dataclass
class RunSummary:
    directory: Path | None
    steps: int
    time: float
    wall_time: float
    rows: list[dict]
    stop_reason: str = "t_end"  # or furrow_radius_below, left_thin_shell_regime

    def __repr__(self) -> str:
        return (f"RunSummary(directory={str(self.directory) if self.directory else None!r}, "
                f"steps={self.steps}, time={self.time:g}, wall_time={self.wall_time:.1f}, "
                f"stop_reason={self.stop_reason!r})")


def build_mesh(config: Config):
    """The initial surface of ``config.geometry`` (with its optional random noise)."""
    g = config.geometry
    if g.shape == "sphere":
        mesh = sphere(g.radius, g.h)
    elif g.shape == "eighth_sphere":
        mesh = eighth_sphere(g.radius, g.h)
    elif g.shape == "ellipsoid":
        mesh = ellipsoid(g.semi_axes, g.h)
    elif g.shape == "flat_patch":
        mesh = flat_patch(g.size, g.h)
    else:
        planes = tuple(SymmetryPlane.parse(p) for p in g.symmetry)
        mesh = load_mesh(g.path, symmetry_planes=planes)
    return perturb(mesh, g.noise, g.seed) if g.noise > 0 else mesh


def perturb(mesh, amplitude: float, seed: int = 0, modes: int = 24, k_max: float = 6.0):
    """Move the nodes along their normals by a smooth random field of RMS ``amplitude × size``.

    The field is a sum of ``modes`` products ``cos(k_x x) cos(k_y y) cos(k_z z)`` with random
    wavenumbers up to ``k_max / size`` — smooth (mesh independent) and even in every coordinate,
    so it is the same on a full cell and on its mirror-reduced domains (``size`` is that of the
    whole cell, :func:`cell_half_size`; the RMS is taken over the simulated nodes).
    """
    rng = np.random.default_rng(seed)
    size = cell_half_size(mesh)
    k = rng.uniform(0.0, k_max / size, size=(modes, 3))
    a = rng.standard_normal(modes)
    x = mesh.nodes
    field = (a[None, :] * np.prod(np.cos(x[:, None, :] * k[None, :, :]), axis=2)).sum(axis=1)
    field -= field.mean()
    field *= amplitude * size / np.sqrt(np.mean(field**2))
    return mesh.with_nodes(x + field[:, None] * nodal_normals(mesh))


def cell_half_size(mesh) -> float:
    """Half the largest extent of the whole cell: along an axis with a mirror plane, the
    largest distance to the plane (the mirrored cell reaches as far on the other side)."""
    x = mesh.nodes
    half = 0.5 * np.ptp(x, axis=0)
    for plane in mesh.symmetry_planes:
        half[plane.axis] = np.abs(x[:, plane.axis] - plane.offset).max()
    return float(half.max())


class Simulation:
    """Configuration -> mesh, solver, volume program and the time loop."""

    def __init__(self, config: Config) -> None:
        self.config = config
        m, n = config.material, config.numerics
        self.material = Material(m.viscosity, m.depolymerization, m.polymerization,
                                 n.shear_penalty, m.thickness_diffusion)
        switches = {name: False for name in n.terms_off}
        self.terms = Terms(formulation=config.model.formulation, coupling=n.coupling,
                           cross_curvature_limit=n.cross_curvature_limit, **switches)
        self.activity = make_activity(config.activity.kind, **config.activity.settings())
        t = config.time
        self.control = TimeControl(t.dt, t.t_end, t.adaptive, t.cfl, t.max_thickness_change,
                                   t.dt_min, t.thickness_scheme, t.tension_cfl)
        self.solver = ShellSolver(self.material, self.terms, n.solver, n.quadrature_degree,
                                  planar=config.geometry.shape == "flat_patch",
                                  thin_check="warn")
        self.evolution = Evolution(self.solver, self.activity,
                                   make_volume_program(config.volume.mode, config.volume.formula),
                                   self.control)

    @classmethod
    def from_file(cls, path: str | Path, overrides: list[str] | None = None) -> Simulation:
        return cls(load_config(path, overrides))

    def initial_state(self) -> State:
        """The state at t = 0. With no ``activity.center`` the band (and the furrow measures)
        are centred on the initial cell's centroid; that centre is written into the
        configuration, so that a resumed run (whose mesh has moved) keeps the same band."""
        mesh = build_mesh(self.config)
        if self.config.activity.center is None:
            self.config.activity.center = tuple(float(c) for c in surface_centroid(mesh))
            self.activity = make_activity(self.config.activity.kind,
                                          **self.config.activity.settings())
            self.evolution.activity = self.activity
        T0 = self.config.material.initial_thickness
        if T0 is None:
            if self.config.geometry.shape in ("sphere", "eighth_sphere"):
                T0 = self.material.steady_thickness(self.config.geometry.radius)
            elif self.material.depolymerization > 0:
                T0 = self.material.polymerization / self.material.depolymerization
            else:
                raise ParameterError("material.initial_thickness is required when k_d = 0")
        if isinstance(T0, str):
            x = mesh.nodes
            thickness = np.broadcast_to(Formula(T0, ("x", "y", "z"))(x=x[:, 0], y=x[:, 1],
                                                                     z=x[:, 2]),
                                        (mesh.n_nodes,)).astype(float)
        else:
            thickness = np.full(mesh.n_nodes, float(T0))
        if not np.all(np.isfinite(thickness)) or thickness.min() <= 0:
            raise ParameterError("material.initial_thickness must be positive everywhere")
        return State(0, 0.0, mesh, thickness, self.control.dt)

    # -- one step and its record --------------------------------------------------------------
    def record_row(self, rec: StepRecord, wall: float) -> dict:
        state, res, mesh = rec.state, rec.result, rec.state.mesh
        geo = res.geometry
        Tq = np.einsum("qa,ea->eq", geo.p2, state.thickness[mesh.triangles])
        area_sim = float(geo.weights.sum())
        t = res.totals
        d_total = t["D_stretch"] + t["D_bend"]
        active_in = sum(t.get("P_" + name, 0.0) for name in ACTIVE_TERMS)  # per term, once
        radii = np.linalg.norm(mesh.nodes[: mesh.n_vertices] - surface_centroid(mesh), axis=1)
        row = {
            "time": state.time, "step": state.step, "dt": rec.dt,
            "volume": rec.volume, "area": rec.area, "pressure": res.pressure,
            "volume_rate": res.volume_rate,
            "pressure_rate": res.pressure if res.pressure_rate is None else res.pressure_rate,
            "thickness_mean": float((Tq * geo.weights).sum() / area_sim),
            "thickness_min": float(state.thickness.min()),
            "thickness_max": float(state.thickness.max()),
            "cortex_volume": float((Tq * geo.weights).sum()) * mesh.multiplicity,
            "D_stretch": t["D_stretch"], "D_bend": t["D_bend"], "D_cross": t["D_cross"],
            "D_shear": t["D_shear"],
            "P_turnover": t["P_turnover"], "P_contractility": t.get("P_contractility", 0.0),
            "P_active_bending": t["P_active_bending"],
            "P_turnover_tension": t.get("P_turnover_tension", 0.0),
            "P_turnover_curvature_tension": t.get("P_turnover_curvature_tension", 0.0),
            "P_turnover_moment": t.get("P_turnover_moment", 0.0),
            "P_active_curvature_tension": t.get("P_active_curvature_tension", 0.0),
            "P_active_moment": t.get("P_active_moment", 0.0),
            "P_pressure": t["P_pressure"],
            "bending_dissipation_share": t["D_bend"] / d_total if d_total > 0 else 0.0,
            "active_bending_share": (t["P_active_bending"] / active_in
                                     if active_in != 0 else 0.0),
            "max_speed": float(np.linalg.norm(res.velocity, axis=1).max()),
            "radius_mean": float(radii.mean()),
            "radius_spread": float((radii.max() - radii.min()) / radii.mean()),
            "thickness_curvature_max": self.solver.thinness,
            "residual": res.residual, "wall_time": wall,
        }
        act = self.config.activity
        furrow = furrow_measures(mesh, state.thickness, act.axis, act.center)
        pt, pc = t.get("P_turnover_tension", 0.0), t.get("P_contractility", 0.0)
        row.update({
            "furrow_radius": furrow.radius, "length": furrow.length,
            "furrow_thickness": furrow.thickness,
            "turnover_power_share": pt / (pt + pc) if abs(pt + pc) > 1e-300 else 0.0,
            "min_quality": float(element_quality(mesh).min()),
            "remeshed": 0.0, "remesh_volume_error": 0.0, "remesh_cortex_error": 0.0,
        })
        return row

    # -- remeshing ----------------------------------------------------------------------------
    def remesh_due(self, state: State) -> bool:
        r = self.config.remeshing
        if r.every and state.step % r.every == 0:
            return True
        return bool(r.min_quality) and float(element_quality(state.mesh).min()) < r.min_quality

    def remesh(self, state: State, max_curvature: np.ndarray) -> State:
        """New mesh for ``state`` with the thickness carried over (see geometry.remesh)."""
        r = self.config.remeshing
        hsiz = r.hsiz or self.config.geometry.h
        sizes = None
        if r.points_per_radius > 0:
            sizes = curvature_sizes(state.mesh, max_curvature, hsiz, r.hmin or hsiz / 4,
                                    r.points_per_radius)
        out = remesh(state.mesh, {"thickness": state.thickness}, r.hausd, hsiz, r.hgrad, sizes)
        info = {"remeshed": 1.0, "remesh_volume_error": out.volume_error,
                "remesh_cortex_error": out.integral_errors.get("thickness", 0.0)}
        return State(state.step, state.time, out.mesh, out.fields["thickness"], state.dt, info)

    def write_fields(self, run: RunDirectory, rec: StepRecord) -> None:
        mesh, res = rec.state.mesh, rec.result
        node = {"velocity": res.velocity, "director": nodal_normals(mesh),
                "thickness": rec.state.thickness, "activity": self.activity(mesh.nodes),
                "mean_curvature": rec.mean_curvature, "divergence": rec.divergence}
        run.fields.write(rec.state.step, rec.state.time, mesh.nodes, mesh.triangles, node,
                         dict(res.densities), mesh.symmetry_planes)

    # -- the loop -----------------------------------------------------------------------------
    def run(self, out: str | Path | None = None, callbacks: tuple[Callback, ...] = (),
            state: State | None = None, run_dir: RunDirectory | None = None,
            progress: bool | None = None, overwrite: bool = False,
            metadata: dict | None = None) -> RunSummary:
        """Run to ``t_end``; with ``out`` everything is written to a run directory.

        ``overwrite`` replaces a run already in ``out``; ``metadata`` (e.g. the command line)
        goes into the manifest. The initial state is built first, so a mistake in the mesh or
        the initial thickness leaves no run directory behind."""
        state = state or self.initial_state()
        if run_dir is None and out is not None:
            run_dir = RunDirectory(out)
            run_dir.create(self.config.to_toml(), overwrite, metadata)
        out_cfg = self.config.output
        show = out_cfg.progress if progress is None else progress
        bar = _Progress(self.control.t_end, state.time, show)
        rows: list[dict] = []
        start = time.perf_counter()
        rec: StepRecord | None = None
        written: set[int] = set()
        stop_radius = self.config.stop.furrow_radius_below
        stop_thin = self.config.stop.thickness_curvature_above or self.terms.dissipative_limit
        stop_reason = "t_end"
        if run_dir is not None:
            run_dir.manifest["n_dofs"] = 3 * state.mesh.n_nodes + 2 * state.mesh.n_edges
            run_dir.manifest["solver"] = self.solver.linear.name
            run_dir.manifest["formulation"] = self.terms.formulation
        try:
            while True:
                dt = self.evolution.step_size(state)
                last = dt <= 1e-12 * self.control.dt
                t0 = time.perf_counter()
                rec = self.evolution.snapshot(state, 0.0 if last else dt)
                if self.control.adaptive and state.step == 0 and not last:
                    # the first step of a run has no previous solve to size it: check it
                    safe = self.evolution.next_dt(rec, dt)
                    if safe < dt:
                        dt = safe
                        rec = self.evolution.snapshot(state, dt)
                row = self.record_row(rec, time.perf_counter() - t0)
                row.update(state.remeshed)
                if stop_radius is not None and row["furrow_radius"] < stop_radius:
                    last = True
                    row["dt"] = 0.0
                    stop_reason = "furrow_radius_below"
                if row["thickness_curvature_max"] > stop_thin:
                    last = True
                    row["dt"] = 0.0
                    stop_reason = "left_thin_shell_regime"
                rows.append(row)
                if run_dir is not None:
                    run_dir.append_row(row)
                    run_dir.add_timings(rec.result.timings)
                    every = out_cfg.fields_every
                    if every and (state.step % every == 0 or last):
                        self.write_fields(run_dir, rec)
                        written.add(state.step)
                for cb in callbacks:
                    cb(rec, row)
                if last:
                    break
                kappa_nodes = rec.max_curvature
                state = self.evolution.update(rec)
                if self.remesh_due(state):
                    t0 = time.perf_counter()
                    state = self.remesh(state, kappa_nodes)
                    if run_dir is not None:
                        run_dir.add_timings({"remesh": time.perf_counter() - t0})
                bar.update(dt, row)
                if run_dir is not None and out_cfg.checkpoint_every and (
                        state.step % out_cfg.checkpoint_every == 0):
                    run_dir.save_checkpoint(state)
                    run_dir.manifest["steps"] = state.step
                    run_dir.write_manifest()
        except KeyboardInterrupt:
            if run_dir is not None:
                run_dir.save_checkpoint(state)
                run_dir.manifest["status"] = "interrupted"
                run_dir.manifest["steps"] = state.step
                run_dir.manifest["wall_time"] = (run_dir.manifest.get("wall_time", 0.0)
                                                 + time.perf_counter() - start)
                run_dir.write_manifest()
            raise
        except Exception as exc:
            if run_dir is not None:
                if rec is not None and rec.state.step not in written:
                    try:  # the last solved state, to see what broke
                        self.write_fields(run_dir, rec)
                    except Exception:  # noqa: BLE001 - the original error matters more
                        pass
                run_dir.manifest["status"] = "failed"
                run_dir.manifest["error"] = f"{type(exc).__name__}: {exc}"
                run_dir.write_manifest()
            raise
        finally:
            bar.close()
        wall = time.perf_counter() - start
        if run_dir is not None:
            run_dir.save_checkpoint(state)
            status = "left_thin_shell_regime" if stop_reason == "left_thin_shell_regime" \
                else "completed"
            run_dir.manifest.update({"status": status, "stop_reason": stop_reason,
                                     "steps": state.step, "final_time": state.time})
            run_dir.manifest["wall_time"] = run_dir.manifest.get("wall_time", 0.0) + wall
            run_dir.write_manifest()
        return RunSummary(run_dir.path if run_dir else None, state.step, state.time, wall, rows,
                          stop_reason)


FINISHED = ("completed", "left_thin_shell_regime")


def resume(path: str | Path, progress: bool | None = None) -> RunSummary:
    """Continue a run from its newest checkpoint (the time series is cut back to it)."""
    status = read_manifest(path).get("status")
    if status in FINISHED:
        raise RunDirectoryError(f"{path} has finished (status {status!r}); nothing to resume")
    run_dir = RunDirectory(path)
    config = load_config(run_dir.path / "config.toml")
    ckpt = run_dir.latest_checkpoint()
    sim = Simulation(config)
    if ckpt is None:
        state = sim.initial_state()
    else:
        state = load_checkpoint(ckpt)
    run_dir.reopen(state.step)
    return sim.run(state=state, run_dir=run_dir, progress=progress)


class _Progress:
    """A tqdm bar over simulated time showing Δt, volume and pressure (no-op if disabled)."""

    def __init__(self, t_end: float, t0: float, enabled: bool) -> None:
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=t_end, initial=t0, unit="t", unit_scale=False,
                            bar_format="{l_bar}{bar}| t={n:.3f}/{total:.3f} [{elapsed}<"
                                       "{remaining}]{postfix}")  # tqdm puts ", " before it

    def update(self, dt: float, row: dict) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"dt={row['dt']:.3g} V={row['volume']:.4f} "
                                     f"P={row['pressure']:.4g}", refresh=False)
            self.bar.update(dt)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
