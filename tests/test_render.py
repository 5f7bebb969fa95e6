"""``activeshell render``: what is drawn (director angle, velocity arrows, colour range), its
options' mistakes in one line, and the animation. Frames are built here (an eighth sphere with
analytic fields), not simulated, so these tests take seconds."""

import json
import math

import numpy as np
import pytest
from pictures import colour_map_ends, drawn, pixels, side_by_side

import activeshell as ash
from activeshell.analysis import render
from activeshell.cli import main
from activeshell.geometry.mirror import mirror
from activeshell.geometry.symmetry import plane_rows
from activeshell.io.fields import FieldWriter

TIMES = (0.0, 0.5, 1.0)


def _velocity(x: np.ndarray) -> np.ndarray:
    """The tangential part of z e_z on the unit sphere (towards the poles): mirror-symmetric
    about the three coordinate planes, zero at the equator and at the poles."""
    z = x[:, 2:3]
    return z * np.array([0.0, 0.0, 1.0]) - z * z * x


def _eighth():
    return ash.eighth_sphere(h=0.3)


def _frame(mesh, time: float = 0.0, director=None) -> dict:
    nodes = mesh.nodes
    return {"nodes": nodes, "triangles": mesh.triangles, "time": time,
            "planes": plane_rows(mesh.symmetry_planes),
            "node": {"director": nodes / np.linalg.norm(nodes, axis=1)[:, None]
                     if director is None else director,
                     "velocity": (1 + time) * _velocity(nodes),
                     "thickness": 0.02 + 0.01 * time * nodes[:, 2] ** 2}}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A run directory with three field frames of the eighth sphere (times 0, 0.5, 1)."""
    path = tmp_path_factory.mktemp("render") / "run"
    path.mkdir()
    mesh = _eighth()
    writer = FieldWriter(path)
    for step, time in enumerate(TIMES):
        fr = _frame(mesh, time)
        writer.write(step, time, fr["nodes"], fr["triangles"], fr["node"], {},
                     planes=mesh.symmetry_planes)
    (path / "manifest.json").write_text(json.dumps({"status": "completed"}))
    return path


def test_the_whole_cell_merges_the_images_and_reflects_vectors_with_the_nodes():
    mesh = _eighth()
    cell = render.whole_cell(_frame(mesh))
    assert len(cell["nodes"]) == mirror(mesh)[0].n_nodes  # nodes on the planes merged
    assert np.allclose(np.linalg.norm(cell["nodes"], axis=1), 1.0)
    # the reflected velocity is the symmetric field itself at every image node
    assert np.allclose(cell["node"]["velocity"], _velocity(cell["nodes"]), atol=1e-14)
    # Max's weights give the exact normal at the nodes of a mesh inscribed in a sphere,
    # outward (the plain area-weighted mean is off by about 2 degrees on this mesh)
    radial = cell["nodes"] / np.linalg.norm(cell["nodes"], axis=1)[:, None]
    assert np.abs(cell["normals"] - radial).max() < 1e-12


def test_director_angle_is_zero_for_the_normal_and_the_tilt_for_a_tilted_director():
    mesh = _eighth()
    normal = mesh.nodes / np.linalg.norm(mesh.nodes, axis=1)[:, None]
    angle, title = render.display_values(render.whole_cell(_frame(mesh)), "director")
    assert "angle" in title and "degrees" in title
    assert angle.shape == (mirror(mesh)[0].n_nodes,) and angle.max() < 1e-10
    # tilted by 25 degrees towards a tangent, on the reduced domain; half of the directors
    # flipped (a director is a direction without sign): 25 degrees on every image too
    tangent = np.cross(normal, [0.3, 0.5, 0.81])
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    tilt = math.radians(25.0)
    tilted = math.cos(tilt) * normal + math.sin(tilt) * tangent
    tilted[::2] *= -1
    angle, _ = render.display_values(render.whole_cell(_frame(mesh, director=tilted)),
                                     "director")
    assert np.allclose(angle, 25.0, atol=1e-9)
    # a director along the surface: 90 degrees
    assert np.allclose(render.director_angle(tangent, normal), 90.0, atol=1e-12)


def test_velocity_arrows_are_one_per_subsampled_node_along_the_velocity():
    cell = render.whole_cell(_frame(_eighth(), 1.0))
    nodes, velocity = cell["nodes"], cell["node"]["velocity"]
    idx = render.arrow_nodes(nodes, 150)
    assert len(np.unique(idx)) == len(idx) and 120 <= len(idx) <= 150
    # spread over the whole cell: every node is near an arrow's base
    gaps = np.linalg.norm(nodes[:, None] - nodes[idx][None], axis=2).min(axis=1)
    assert gaps.max() < 0.45
    scale = 0.7
    arrows = render.arrow_glyphs(nodes[idx], velocity[idx], scale)
    template = render._arrow_template()
    m = template.n_points
    assert arrows.n_points == len(idx) * m and arrows.n_cells == len(idx) * template.n_cells
    tip = int(np.argmax(template.points[:, 0]))  # the template runs from 0 to (1, 0, 0)
    blocks = np.asarray(arrows.points).reshape(len(idx), m, 3)
    assert np.allclose(blocks[:, tip] - nodes[idx], scale * velocity[idx], atol=1e-12)
    # in the picture: as many arrows as the subsample, along the reflected velocity
    plotter = render.build_plotter([_frame(_eighth(), 1.0)], "velocity",
                                   style=render.RenderStyle(arrows=150))
    try:
        drawn = plotter.renderers[0].actors["arrows"].mapper.dataset
    finally:
        plotter.close()
    blocks = np.asarray(drawn.points).reshape(-1, m, 3)
    assert len(blocks) == len(idx)
    step, speed = blocks[:, tip] - nodes[idx], np.linalg.norm(velocity[idx], axis=1)
    moving = speed > 1e-3
    ratio = np.linalg.norm(step[moving], axis=1) / speed[moving]  # one length per speed
    assert moving.sum() > 50 and np.ptp(ratio) < 1e-9 * ratio.max()
    assert np.allclose(step[moving] / ratio[:, None], velocity[idx][moving], atol=1e-9)


def _surface_ranges(plotter, columns: int) -> list[tuple[float, float]]:
    return [tuple(plotter.renderers[i].actors["surface"].mapper.scalar_range)
            for i in range(columns)]


def test_the_colour_range_given_is_the_one_used_and_by_default_spans_the_frames():
    frames = [_frame(_eighth(), t) for t in (0.0, 1.0)]
    plotter = render.build_plotter(frames, "thickness",
                                   style=render.RenderStyle(clim=(0.01, 0.05)))
    try:
        assert _surface_ranges(plotter, 2) == [(0.01, 0.05)] * 2
        # the time label spelled out ("t" alone reads as a dagger in VTK's font)
        labels = [plotter.renderers[i].actors["time"].GetText(7) for i in range(2)]
        assert labels == ["time = 0", "time = 1"]
    finally:
        plotter.close()
    plotter = render.build_plotter(frames, "thickness")
    try:
        # thickness 0.02 everywhere at t = 0, 0.02 to 0.03 at t = 1: one range for both
        lo, hi = _surface_ranges(plotter, 2)[0]
        assert _surface_ranges(plotter, 2) == [(lo, hi)] * 2
        assert lo == pytest.approx(0.02) and hi == pytest.approx(0.03)
    finally:
        plotter.close()


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("activeshell: error: "), err
    return lines[0]


@pytest.mark.parametrize("args,says", [
    (["--cmap", "virdis"], "did you mean viridis"),
    (["--clim", "0.03"], "two numbers LO,HI"),
    (["--clim", "0.03,0.01"], "LO < HI"),
    (["--clim", "a,b"], "two numbers"),
    (["--view", "front"], "side, oblique, top"),
    (["--movie", "cell.avi"], "must be .gif or .mp4"),
    (["--movie", "cell"], "must be .gif or .mp4"),
    (["--movie", "cell.gif", "--frames", "2"], "leave out --frames"),
    (["--field", "nope"], "no field 'nope'; node fields: director, thickness, velocity"),
])
def test_render_mistakes_are_one_line_and_exit_2(run_dir, tmp_path, capsys, args, says,
                                                  monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["render", str(run_dir), *args]) == 2
    assert says in _one_error_line(capsys)
    assert not list(tmp_path.iterdir()) and not (run_dir / "render_thickness.png").exists()


def test_mp4_without_imageio_ffmpeg_is_one_line(run_dir, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(render, "_has_ffmpeg", lambda: False)
    assert main(["render", str(run_dir), "--movie", str(tmp_path / "cell.mp4")]) == 2
    assert "pip install imageio-ffmpeg" in _one_error_line(capsys)
    assert not (tmp_path / "cell.mp4").exists()


def test_movie_has_one_picture_per_field_frame_and_one_colour_range(run_dir, tmp_path,
                                                                     monkeypatch):
    import imageio.v3 as iio

    ranges = []
    draw = render._Scene.draw

    def spy(self, column, cell, field, look):
        ranges.append(look.clim)
        return draw(self, column, cell, field, look)

    monkeypatch.setattr(render._Scene, "draw", spy)
    gif = tmp_path / "cell.gif"
    assert main(["render", str(run_dir), "--movie", str(gif), "--cmap", "magma",
                 "--view", "oblique"]) == 0
    pictures = iio.imread(gif, index=None)
    assert pictures.shape[0] == len(TIMES) == len(list(run_dir.glob("fields_*.h5")))
    assert pictures.shape[1:] == (640, 640, 3)
    assert not np.array_equal(pictures[0], pictures[-1])
    # the range over the whole run (thickness 0.02 to 0.03), the same in every picture
    assert len(ranges) == len(TIMES) and len(set(ranges)) == 1
    assert ranges[0] == pytest.approx((0.02, 0.03))
    ranges.clear()
    assert main(["render", str(run_dir), "--movie", str(gif), "--clim", "0,0.1"]) == 0
    assert ranges == [(0.0, 0.1)] * len(TIMES)


def test_png_options_and_the_default_name(run_dir, capsys):
    assert main(["render", str(run_dir), "--field", "director", "--view", "top",
                 "--clim", "0,90", "--cmap", "plasma", "--frames", "2"]) == 0
    assert "frames at t = 0, 1" in capsys.readouterr().out
    # two cells seen from the top above a colour bar in plasma: the bar spans the map, the
    # cells cover a disk each (measured 61 % of each half with its title)
    picture = pixels(run_dir / "render_director.png")
    above = drawn(picture)[: int(0.8 * picture.shape[0])]
    assert side_by_side(above) == 2
    half = above.shape[1] // 2
    assert all(0.3 < part.mean() < 0.8 for part in (above[:, :half], above[:, half:]))
    assert min(colour_map_ends(picture, "plasma")) > 0
