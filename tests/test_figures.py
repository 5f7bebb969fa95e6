"""A figure for every study: the panels `plot` chooses from what a run has, what `render`
draws of a confinement and of a cell field, where its arrows go and what colour they are, and
sweep figures of talk size in the format asked. Each test looks at what a picture shows
(actors, colour ranges, pixels off the background), not at its file size."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import activeshell as ash
from activeshell.analysis import obstacle_surfaces as render_obstacles
from activeshell.analysis import render
from activeshell.analysis.plots import _run_config, panels_for
from activeshell.cli import main
from activeshell.formula import Formula
from activeshell.geometry.obstacles import PlatesObstacle, SphereObstacle
from activeshell.geometry.symmetry import plane_rows
from activeshell.io.results import read_timeseries

#: the oblique camera of the pictures below
OBLIQUE = render.RenderStyle(view="oblique")
#: short axisymmetric runs of each study (about a second each)
SHORT = ["geometry.h=0.04", "time.t_end=0.6", "output.fields_every=3",
         "output.checkpoint_every=0"]


def _run(tmp_path: Path, example: str, *extra: str) -> Path:
    out = tmp_path / example
    args = ["run", f"examples/{example}.toml", "--out", str(out), "--quiet"]
    for s in (*SHORT, *extra):
        args += ["--set", s]
    assert main(args) == 0
    return out


def _panel_columns(run: Path) -> list[str]:
    return [p.columns[0] for p in panels_for(_run_config(run), read_timeseries(run))]


def test_plot_chooses_the_panels_of_each_study(tmp_path):
    plates = _panel_columns(_run(tmp_path, "plate_compression_axisymmetric"))
    assert plates[:2] == ["plate_force", "contact_area"]          # the study's own first
    assert "contact_force" not in plates and "furrow_radius" not in plates
    shell = _panel_columns(_run(tmp_path, "cytokinesis_eggshell_axisymmetric"))
    assert shell[:3] == ["furrow_radius", "contact_force", "contact_area"]  # NaN plate force
    ring = _panel_columns(_run(tmp_path, "self_organised_ring_axisymmetric"))
    assert ring[:2] == ["furrow_radius", "c_min"]
    free = _panel_columns(_run(tmp_path, "hypo_osmotic_in_sphere_axisymmetric",
                               "time.t_end=0.3"))
    assert free[:2] == ["contact_force", "contact_area"] and "furrow_radius" not in free
    for columns in (plates, shell, ring, free):   # and every run's standard panels
        assert {"volume", "pressure", "thickness_mean", "D_stretch"} <= set(columns)


def _sphere_frames(times=(0.0, 1.0), speed=lambda t: 0.2 * t, cell_field=False):
    """Frames of a unit eighth sphere swelling radially at ``speed(t)``, with the thickness
    and (optionally) a cell field that grows with the height of each triangle."""
    mesh = ash.eighth_sphere(h=0.3)
    frames = []
    for t in times:
        nodes = mesh.nodes
        radial = nodes / np.linalg.norm(nodes, axis=1)[:, None]
        frame = {"nodes": nodes, "triangles": mesh.triangles, "time": t,
                 "planes": plane_rows(mesh.symmetry_planes),
                 "node": {"velocity": speed(t) * radial, "thickness": 0.02 + 0.0 * nodes[:, 0],
                          "director": radial}}
        if cell_field:
            heights = nodes[mesh.triangles[:, :3], 2].mean(axis=1)
            frame["cell"] = {"contact_pressure": heights * (1 + t)}
        frames.append(frame)
    return frames


def _picture(plotter) -> np.ndarray:
    try:
        return np.asarray(plotter.screenshot(return_img=True))[..., :3].astype(int)
    finally:
        plotter.close()


def _off_background(image: np.ndarray, background=(255, 255, 255)) -> np.ndarray:
    return np.abs(image - np.asarray(background)).sum(axis=2) > 30


def test_render_draws_the_plates_at_their_gap_and_translucent(tmp_path):
    frames = _sphere_frames()
    plates = PlatesObstacle(np.zeros(3), np.array([0.0, 0.0, 1.0]), Formula("2.2 - 0.2*t"))
    plotter = render.build_plotter(frames, "thickness", obstacle=plates)
    try:
        for column, t in enumerate((0.0, 1.0)):
            actors = plotter.renderers[column].actors
            heights = sorted(actors[f"obstacle_{i}"].mapper.dataset.points[:, 2].mean()
                             for i in (0, 1))
            assert heights == pytest.approx([-(1.1 - 0.1 * t), 1.1 - 0.1 * t])
            assert all(actors[f"obstacle_{i}"].prop.opacity == render.OBSTACLE_OPACITY < 0.5
                       for i in (0, 1))
    finally:
        plotter.close()
    # in the picture: light grey where the plates are seen against the white background
    bare = _light_grey(_picture(render.build_plotter(frames, "thickness", style=OBLIQUE)))
    held = _light_grey(_picture(render.build_plotter(frames, "thickness", style=OBLIQUE,
                                                     obstacle=plates)))
    assert held.mean() > 0.05 and held.sum() > 20 * bare.sum()


def _light_grey(image: np.ndarray) -> np.ndarray:
    """Pixels of a translucent grey over white: even channels between 190 and 245."""
    return (image.min(axis=2) >= 190) & (image.max(axis=2) <= 245) & (np.ptp(image, axis=2) < 8)


def test_render_draws_a_sphere_shell_around_the_cell():
    frames = _sphere_frames(times=(0.0,))
    shell = SphereObstacle(np.zeros(3), 1.2)
    plotter = render.build_plotter(frames, "thickness", obstacle=shell)
    try:
        points = plotter.renderers[0].actors["obstacle_0"].mapper.dataset.points
        assert np.allclose(np.linalg.norm(points, axis=1), 1.2, atol=1e-6)
    finally:
        plotter.close()


def test_render_draws_an_ellipsoid_and_a_mesh_file_shell(tmp_path):
    import meshio

    from activeshell.geometry.obstacles import EllipsoidObstacle, MeshObstacle

    egg = EllipsoidObstacle(np.array([0.0, 0.0, 0.1]), np.array([0.9, 0.9, 1.5]))
    (shell,) = render_obstacles.obstacle_surfaces(egg, 0.0, 1.0)
    rel = (np.asarray(shell.points) - egg.center) / egg.semi_axes
    assert np.allclose(np.linalg.norm(rel, axis=1), 1.0, atol=1e-6)
    # a closed surface read from a file, about its centre: its triangles as they are
    sphere = ash.sphere(radius=1.3, h=0.4)
    path = tmp_path / "shell.vtk"
    meshio.write(path, meshio.Mesh(sphere.nodes, [("triangle6", sphere.triangles[:, [
        0, 1, 2, 5, 3, 4]])]))
    from activeshell.geometry.meshfile import load_mesh

    cast = MeshObstacle(np.array([0.0, 0.0, 0.2]), load_mesh(path))
    (drawn,) = render_obstacles.obstacle_surfaces(cast, 0.0, 1.0)
    assert drawn.n_cells == 4 * sphere.n_elements
    assert np.allclose(np.linalg.norm(np.asarray(drawn.points) - cast.center, axis=1), 1.3,
                       atol=1e-6)


def test_render_colours_a_cell_field_by_triangle(tmp_path):
    frames = _sphere_frames(cell_field=True)
    plotter = render.build_plotter(frames, "contact_pressure")
    try:
        surface = plotter.renderers[1].actors["surface"].mapper
        # one value per flat triangle: the P2 triangle's, on each of its four parts and
        # every mirror image (8 images of the eighth sphere)
        values = surface.dataset.cell_data["values"]
        assert len(values) == 4 * 8 * len(frames[1]["triangles"])
        assert surface.scalar_map_mode == "cell"
        # the images carry the field of the triangles they reflect: its range over both frames
        heights = frames[1]["nodes"][frames[1]["triangles"][:, :3], 2].mean(axis=1)
        assert surface.scalar_range == pytest.approx((heights.min(), 2 * heights.max()))
    finally:
        plotter.close()


def test_arrows_stay_below_the_label():
    # a fast swelling (arrows a quarter of the radius beyond the surface) and a still frame:
    # the camera holds the arrows' tips, so no arrow is drawn in the rows of the label
    frames = _sphere_frames(times=(0.0, 1.0), speed=lambda t: 0.5 * t)
    with_arrows = _picture(render.build_plotter(frames, "velocity", style=OBLIQUE))
    without = _picture(render.build_plotter(
        frames, "velocity", style=render.RenderStyle(view="oblique", arrows=0)))
    drawn = _off_background(without).any(axis=1)
    label_end = int(np.argmin(drawn[int(np.argmax(drawn)):])) + int(np.argmax(drawn))
    arrows = (with_arrows != without).any(axis=2).any(axis=1)
    assert 10 < label_end < 100 and arrows.any()
    assert int(np.argmax(arrows)) > label_end   # the first row an arrow is in


def test_arrows_stand_out_from_the_colour_under_them():
    # on magma white over its dark low end, black over its light high end
    colours = render.arrow_colours(np.array([0.0, 0.1, 0.9, 1.0]), (0.0, 1.0), "magma")
    assert colours.tolist() == [[1, 1, 1], [1, 1, 1], [0, 0, 0], [0, 0, 0]]
    assert render.arrow_colours(np.array([0.0]), (0.0, 1.0), "Greys").tolist() == [[0, 0, 0]]


@pytest.mark.parametrize("cmap, background", [("magma", (255, 255, 255)),
                                              ("YlOrRd", (38, 38, 38))])
def test_the_background_contrasts_with_the_low_end_of_the_colour_map(cmap, background):
    # a frame at the low end of the range (zero velocity) still shows as a shape
    frames = _sphere_frames(times=(0.0, 1.0), speed=lambda t: 0.2 * t)
    image = _picture(render.build_plotter(frames, "velocity",
                                                  style=render.RenderStyle(cmap=cmap)))
    assert tuple(image[2, 2]) == background
    still = image[:, : image.shape[1] // 2]   # the frame at t = 0
    assert _off_background(still[40:-render._Scene.BAR], background).mean() > 0.05


def _write_sweep(path: Path) -> Path:
    path.mkdir()
    columns = ["activity.overactivity", "run", "final_furrow_radius", "divided", "outcome",
               "division_time", "final_time", "stop_reason", "steps", "wall_time", "run_dir",
               "error"]
    rows = [[2.0, "run_000", 0.8, "false", "stalled", "nan", 5.0, "furrow_stalled", 10, 1.0,
             "", ""],
            [20.0, "run_001", 0.06, "true", "divided", 4.0, 4.0, "furrow_radius_below", 9, 1.0,
             "", ""]]
    with (path / "sweep.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        writer.writerows(rows)
    return path


def test_sweep_figures_are_talk_sized_and_in_the_format_asked(tmp_path, capsys):
    sweep = _write_sweep(tmp_path / "sweep")
    assert main(["plot", str(sweep)]) == 0
    with Image.open(sweep / "bifurcation_furrow_radius.png") as picture:
        assert picture.width >= 1600
        pixels = np.asarray(picture.convert("RGB")).astype(int)
    assert _off_background(pixels).mean() > 0.02   # axes, markers, labels drawn
    for fmt, magic in (("pdf", b"%PDF"), ("svg", b"<?xml")):
        assert main(["plot", str(sweep), "--format", fmt]) == 0
        assert (sweep / f"bifurcation_furrow_radius.{fmt}").read_bytes().startswith(magic)
    assert main(["plot", str(sweep), "--out", str(tmp_path / "b.svg")]) == 0
    assert (tmp_path / "b.svg").read_bytes().startswith(b"<?xml")


def test_a_render_into_a_vector_format_is_refused_in_one_line(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "manifest.json").write_text(json.dumps({"status": "completed"}))
    assert main(["render", str(run), "--out", str(tmp_path / "cell.pdf")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "a render is a picture" in err
    assert not (tmp_path / "cell.pdf").exists()
