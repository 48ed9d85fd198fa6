"""The ``phongview render`` command: the success path and one line for each bad input."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import BOUND_LSB, max_error
from PIL import Image

from phongview import load_scene
from phongview.cli.main import main
from phongview.geometry import shapes
from phongview.model.reference import render_reference

ROOT = Path(__file__).resolve().parent.parent
MODELS = Path(__file__).parent / "models"


def run(args, capsys):
    code = main(args)
    err = capsys.readouterr().err
    return code, err


def test_default_scene_renders(tmp_path, capsys, renderer):
    out = tmp_path / "cow.png"
    code, err = run(["render", "-o", str(out), "--size", "160x120"], capsys)
    assert code == 0, err
    image = np.asarray(Image.open(out))
    assert image.shape == (120, 160, 3)  # opaque: no alpha channel to say nothing
    assert image.std() > 10  # not blank


def test_only_a_transparent_image_keeps_its_alpha(tmp_path, capsys, renderer):
    out, scene = tmp_path / "cow.png", tmp_path / "clear.toml"
    cow = (Path(__file__).resolve().parents[1] / "assets" / "cow.obj").as_posix()
    scene.write_text(f'[mesh]\npath = "{cow}"\n[render]\ntransparent = true\n')
    code, err = run(["render", "--scene", str(scene), "-o", str(out), "--size", "160x120"],
                    capsys)
    assert code == 0, err
    image = np.asarray(Image.open(out))
    assert image.shape == (120, 160, 4) and image[0, 0, 3] == 0 and image[..., 3].max() == 255


def test_output_defaults_to_mesh_name_in_cwd(tmp_path, capsys, monkeypatch, renderer):
    monkeypatch.chdir(tmp_path)
    code, err = run(["render", str(MODELS / "featuretype.STL"), "--size", "64x48"], capsys)
    assert code == 0, err
    assert (tmp_path / "featuretype.png").is_file()


def test_one_shot_render_bounds_software_memory(tmp_path, capsys, monkeypatch, renderer):
    """The CLI renders one frame: on llvmpipe it draws in finished batches (less memory for
    a little speed); a Renderer of the API keeps one draw per surface."""
    from phongview.gl.renderer import SOFTWARE_BATCH, Renderer

    seen = []
    original = Renderer.render

    def spy(self, scene, mesh=None):
        seen.append(self.batch_triangles)
        return original(self, scene, mesh)

    monkeypatch.setattr(Renderer, "render", spy)
    code, err = run(["render", str(MODELS / "featuretype.STL"), "--size", "64x48", "-o",
                     str(tmp_path / "out.png")], capsys)
    assert code == 0, err
    assert seen == [SOFTWARE_BATCH if renderer.software else 0]
    assert renderer.batch_triangles == 0


def test_scene_file_matches_reference(tmp_path, capsys, renderer):
    """What an independent check does: a scene in the contract, rendered by the CLI."""
    from phongview.geometry.mesh import Mesh

    mesh_path = tmp_path / "plane.obj"
    plane: Mesh = shapes.plane(size=20.0, divisions=4)
    s = plane.surfaces[0]
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in s.positions]
    lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in s.normals]
    lines += [f"f {a + 1}//{a + 1} {b + 1}//{b + 1} {c + 1}//{c + 1}" for a, b, c in s.indices]
    mesh_path.write_text("\n".join(lines) + "\n")
    scene_path = tmp_path / "s.toml"
    scene_path.write_text('''
[mesh]
path = "plane.obj"
[material]
ambient = [0.1, 0.1, 0.1]
diffuse = [0.6, 0.5, 0.4]
specular = [0.5, 0.5, 0.5]
shininess = 20.0
[[light]]
type = "directional"
direction = [0.2, 0.1, -1.0]
[[light]]
type = "point"
position = [0.6, 0.8, 1.5]
diffuse = [0.5, 0.4, 0.3]
[camera]
position = [0.3, 0.2, 3.0]
target = [0.0, 0.0, 0.0]
[render]
width = 120
height = 90
msaa = 0
''')
    out = tmp_path / "out.png"
    code, err = run(["render", "--scene", str(scene_path), "-o", str(out)], capsys)
    assert code == 0, err
    image = np.asarray(Image.open(out))
    scene = load_scene(scene_path)
    ref = render_reference(scene, renderer.meshes.get(scene.mesh))
    assert ref.covered.all()
    assert max_error(image, ref.rgba) <= BOUND_LSB


def _bad_mesh(tmp_path: Path) -> Path:
    path = tmp_path / "broken.ply"
    path.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\nend_header\n\x00")
    return path


def _scene_with(tmp_path: Path, body: str) -> Path:
    (tmp_path / "m.stl").write_bytes((MODELS / "featuretype.STL").read_bytes())
    path = tmp_path / "bad.toml"
    path.write_text('[mesh]\npath = "m.stl"\n' + body)
    return path


BAD_INPUTS = {
    "missing file": (lambda t: ["render", str(t / "nope.obj")], "not found"),
    "unreadable mesh": (lambda t: ["render", str(_bad_mesh(t))], "broken.ply"),
    "unknown scene key": (lambda t: ["render", "--scene",
                                     str(_scene_with(t, "[render]\nwidht = 3\n"))], "widht"),
    "negative shininess": (lambda t: ["render", "--scene",
                                      str(_scene_with(t, "[material]\nshininess = -2.0\n"))],
                           "material.shininess"),
    "two-component colour": (lambda t: ["render", "--scene",
                                        str(_scene_with(t, "[material]\ndiffuse = [1, 0]\n"))],
                             "material.diffuse"),
    "zero size": (lambda t: ["render", "--size", "0x10"], "--size"),
    "bad size": (lambda t: ["render", "--size", "big"], "--size"),
    "bad msaa": (lambda t: ["render", "--msaa", "-4"], "--msaa"),
    "no workers": (lambda t: ["batch", str(t), "--workers", "0"], "number of workers"),
    "missing output dir": (lambda t: ["render", "-o", str(t / "no" / "x.png")], "directory"),
    "missing scene": (lambda t: ["render", "--scene", str(t / "none.toml")], "not found"),
    "a device": (lambda t: ["render", os.devnull], "is not a regular file"),
    "an unsigned up axis of no name": (lambda t: ["render", "--up", "W"], "argument --up"),
    # Python's float("1_0") is 10: a number on the command line has no digit groups
    "an underscore in a colour": (lambda t: ["render", "--background", "1_0,0,0"],
                                  "argument --background"),
    "an underscore in a size": (lambda t: ["render", "--size", "8_0x60"], "argument --size"),
    "an underscore in a count": (lambda t: ["render", "--turntable", "1_0"],
                                 "argument --turntable"),
    "an underscore in a rate": (lambda t: ["render", "--turntable", "4", "--fps", "3_0"],
                                "argument --fps"),
    "an underscore in a view count": (lambda t: ["batch", str(MODELS / "sphere.obj"), "-o",
                                                 str(t / "b"), "--views", "random:1_0"],
                                      "--views"),
    "another script's digits": (lambda t: ["render", "--size", "\uff18" "0x60"],
                                "argument --size"),
    "infinite GPUs": (lambda t: ["batch", str(MODELS / "sphere.obj"), "-o", str(t / "b"),
                                 "--ray", "--gpus-per-actor", "inf"],
                      "argument --gpus-per-actor"),
    "an underscore in a batch seed": (lambda t: ["batch", str(MODELS / "sphere.obj"), "-o",
                                                 str(t / "b"), "--seed", "1_0"],
                                      "argument --seed"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_is_one_line(tmp_path, capsys, monkeypatch, case):
    monkeypatch.chdir(tmp_path)
    make_args, needle = BAD_INPUTS[case]
    args = make_args(tmp_path)
    before = set(os.listdir(tmp_path))
    try:
        code = main(args + ["-o", str(tmp_path / "out.png")] if "-o" not in args else args)
    except SystemExit as exc:  # argparse: our one line, exit 2
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0
    assert len(err) == 1 and err[0].startswith("phongview: error: ") and needle in err[0], err
    assert "Traceback" not in "\n".join(err)
    assert set(os.listdir(tmp_path)) == before  # nothing written


def test_console_script_and_module_entry(needs_gl, tmp_path):
    out = tmp_path / "m.png"
    proc = subprocess.run([sys.executable, "-m", "phongview", "render",
                           str(MODELS / "featuretype.STL"),
                           "--size", "64x48", "-o", str(out)], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert Image.open(out).size == (64, 48)


def test_default_scene_render_skips_trimesh_and_scipy(needs_gl, tmp_path):
    """The lean one-shot path: the bundled OBJ takes the fast reader, no trimesh import."""
    code = ("import sys; from phongview.cli.main import main; "
            f"rc = main(['render', '--size', '32x24', '-o', {str(tmp_path / 'c.png')!r}]); "
            "bad = [m for m in ('trimesh', 'scipy', 'glfw', 'imgui_bundle') if m in sys.modules]; "
            "print(bad); sys.exit(rc or (1 if bad else 0))")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_render_imports_no_window_toolkit(needs_gl, tmp_path):
    code = ("import sys; from phongview.cli.main import main; "
            f"rc = main(['render', {str(MODELS / 'featuretype.STL')!r}, '--size', '32x24', "
            f"'-o', {str(tmp_path / 'a.png')!r}]); "
            "bad = [m for m in ('glfw', 'imgui_bundle') if m in sys.modules]; "
            "print(bad); sys.exit(rc or (1 if bad else 0))")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


@pytest.mark.parametrize("module,package", [("glfw", "glfw"), ("imgui_bundle", "imgui-bundle")])
def test_missing_viewer_library_is_one_line(capsys, monkeypatch, module, package):
    """glfw and imgui-bundle are default dependencies; an install without one still gets a
    line naming the package, not an internal error."""
    for name in [m for m in sys.modules if m == "phongview.ui.viewer"
                 or m.startswith(("phongview.ui.panel", f"{module}."))]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, module, None)  # import raises ModuleNotFoundError
    code, err = run(["view"], capsys)
    lines = err.strip().splitlines()
    assert code != 0 and len(lines) == 1, err
    assert lines[0].startswith("phongview: error: ") and package in lines[0]
    assert "internal error" not in lines[0]


def test_no_viewer_extra_is_needed():
    """The plain install's dependencies include the viewer's libraries ([viewer] is an alias)."""
    import tomllib

    project = tomllib.loads((Path(__file__).parent.parent / "pyproject.toml").read_text())
    names = {d.split(">")[0].split("=")[0].strip() for d in project["project"]["dependencies"]}
    assert {"glfw", "imgui-bundle", "pyrr", "tomli-w"} <= names


def test_background_flag_as_batch_has_it(tmp_path, capsys, renderer):
    """``render --background``: a linear colour, or transparent (RGBA), as for a batch."""
    out = tmp_path / "b.png"
    code, err = run(["render", "-o", str(out), "--size", "40x30", "--background",
                     "transparent"], capsys)
    assert code == 0, err
    assert np.asarray(Image.open(out))[0, 0, 3] == 0
    code, err = run(["render", "-o", str(out), "--size", "40x30", "--background", "1,0,0",
                     "--color-space", "linear"], capsys)
    assert code == 0, err
    assert tuple(np.asarray(Image.open(out))[0, 0]) == (255, 0, 0)
    with pytest.raises(SystemExit) as exited:
        run(["render", "-o", str(out), "--background", "red"], capsys)
    assert exited.value.code == 2
    assert "argument --background: expected R,G,B" in capsys.readouterr().err


def test_a_background_colour_is_opaque_over_a_transparent_scene_in_render_and_batch(
        tmp_path, capsys, renderer):
    """One meaning of --background for render and batch (a review found batch kept the
    scene file's transparency under a colour)."""
    from phongview.batch.run import template_scene
    from phongview.scene.options import SceneOptions

    cow = (Path(__file__).resolve().parents[1] / "assets" / "cow.obj").as_posix()
    scene = tmp_path / "clear.toml"
    scene.write_text(f'[mesh]\npath = "{cow}"\n[render]\ntransparent = true\n')
    batch_scene = template_scene(SceneOptions(scene=str(scene), background=(1.0, 0.0, 0.0)))
    assert not batch_scene.render.transparent and batch_scene.render.background == (1, 0, 0)
    out = tmp_path / "r.png"
    code, err = run(["render", "--scene", str(scene), "-o", str(out), "--size", "40x30",
                     "--background", "1,0,0"], capsys)
    assert code == 0, err
    assert Image.open(out).mode == "RGB"


def test_values_that_begin_with_a_dash_and_usage_conflicts(tmp_path, capsys, renderer):
    """Found by a fuzz run: ``--up -Z`` said "expected one argument" (only ``--up=-Z``
    worked); ``--background nan,0,0`` failed late, as a scene error with exit 1; and
    ``--turntable`` with ``--duration`` is a usage error (exit 2)."""
    out = tmp_path / "u.png"
    code, err = run(["render", str(MODELS / "featuretype.STL"), "--up", "-Z", "--size",
                     "24x18", "-o", str(out)], capsys)
    assert code == 0, err
    for value, said in (("nan,0,0", "components must be finite"),
                        ("-1,0,0", "colour components must be >= 0")):
        with pytest.raises(SystemExit) as exited:
            run(["render", "--background", value, "-o", str(out)], capsys)
        err = capsys.readouterr().err
        assert exited.value.code == 2 and f"argument --background: {said}" in err, err
    code, err = run(["render", "--turntable", "2", "--duration", "1", "-o",
                     str(tmp_path / "x.gif")], capsys)
    assert code == 2 and "give one" in err


def test_no_flag_looks_like_a_value_that_begins_with_a_dash():
    """The parser takes -Z and -1,0,0 as values (``_Parser``'s matcher): only while no flag
    of any subcommand matches that pattern, or every negative value would read as a flag."""
    from phongview.cli.main import _subcommands, build_parser

    parser = build_parser()
    for p in (parser, *_subcommands(parser).values()):
        for action in p._actions:
            for flag in action.option_strings:
                assert not p._negative_number_matcher.match(flag), flag


def test_usage_conflicts_name_the_help_and_cameras_out_is_not_the_clip(tmp_path, capsys):
    code, err = run(["bench", "--pyrender-python", sys.executable], capsys)
    assert code == 2 and err.strip() == ("phongview: error: --pyrender-python goes with "
                                         "--batch (see phongview bench --help)")
    clip = tmp_path / "x.gif"
    code, err = run(["render", str(MODELS / "featuretype.STL"), "--turntable", "2",
                     "--cameras-out", str(clip), "-o", str(clip)], capsys)
    assert code == 2 and "--cameras-out names the clip's own file" in err
    assert not clip.exists()


@pytest.mark.parametrize("save, said", [("out.png", "--save writes a scene file (.toml)"),
                                        ("no/a.toml", "output directory does not exist")])
def test_the_viewers_save_path_is_checked_before_the_window(tmp_path, capsys, save, said):
    """Found by a new-user trial: ``view --save out.png`` wrote TOML into a .png, and a
    missing folder was said only at Ctrl+S, after the work."""
    code, err = run(["view", "--save", str(tmp_path / save)], capsys)
    assert code == 2 if save.endswith(".png") else code == 1
    assert err.strip().splitlines() == [err.strip()] and said in err, err
    assert list(tmp_path.iterdir()) == []


def test_default_names_keep_the_mesh_name_to_its_last_dot(tmp_path, capsys, monkeypatch,
                                                          renderer):
    """part.v1.stl's image is part.v1.png: cut at the first dot, part.v2.ply's replaced it.
    A compressed mesh loses both extensions."""
    from phongview.io.surfaces import mesh_stem

    assert [mesh_stem(n) for n in ("part.v1.stl", "rock.obj.bz2", "a.tar.gz", ".hidden")] == [
        "part.v1", "rock", "a", ".hidden"]
    monkeypatch.chdir(tmp_path)
    shutil.copy(MODELS / "featuretype.STL", tmp_path / "part.v1.stl")
    code, err = run(["render", "part.v1.stl", "--size", "24x18"], capsys)
    assert code == 0, err
    assert (tmp_path / "part.v1.png").is_file() and not (tmp_path / "part.png").exists()


def _command(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    """``phongview ARGS`` through the console script's entry (``run``), in a process whose
    own exit handler says whether Python's teardown ran; it writes to stdout unflushed."""
    code = ("import atexit, sys; atexit.register(print, 'teardown ran'); "
            "print('before', end=''); "
            f"sys.argv = ['phongview', *{args!r}]; "
            "from phongview.cli.main import run; run()")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd)


def test_render_ends_the_process_at_once_with_its_output_whole(needs_gl, tmp_path):
    """After render, ``run`` skips Python's teardown (30-55 ms of a one-shot render), and
    what was said and written is all there: the streams flushed, the image complete."""
    out = tmp_path / "cow.png"
    proc = _command(["render", "-v", "--size", "64x48", "-o", str(out)], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "before"  # flushed, and no teardown
    assert proc.stderr.strip().splitlines()[-1] == f"phongview: wrote {out}"
    in_process = tmp_path / "again.png"
    assert main(["render", "--size", "64x48", "-o", str(in_process)]) == 0
    assert np.array_equal(np.asarray(Image.open(out)), np.asarray(Image.open(in_process)))


def test_a_failed_render_ends_at_once_with_its_one_line(tmp_path):
    proc = _command(["render", str(tmp_path / "missing.obj")], tmp_path)
    assert proc.returncode == 1
    assert proc.stdout == "before"
    assert proc.stderr.strip().splitlines() == [
        f"phongview: error: mesh file not found: {tmp_path / 'missing.obj'}"]


@pytest.mark.parametrize("args,code", [
    (["--version"], 0), ([], 2),
    (["batch", "nothing-here.obj", "-o", "out", "--ray", "local"], 2)])
def test_other_commands_end_through_the_teardown(tmp_path, args, code):
    """Only render and a local batch end at once: a batch on Ray has Ray's shutdown to
    run, the viewer holds a window, and argparse's own exits are Python's."""
    proc = _command(args, tmp_path)
    assert proc.returncode == code, proc.stderr
    assert proc.stdout.startswith("before") and proc.stdout.rstrip().endswith("teardown ran")


def test_a_local_batch_ends_at_once_with_its_outputs_whole(needs_gl, tmp_path):
    """A batch on local workers ends as render does, once its workers have ended and its
    index is written: what it said and wrote is all there."""
    out = tmp_path / "out"
    proc = _command(["batch", str(MODELS / "sphere.obj"), "-o", str(out), "--views",
                     "front,side", "--size", "32x24", "--msaa", "0", "--workers", "2"],
                    tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "before"
    assert "1 item rendered, 0 failed" in proc.stderr.strip().splitlines()[-1]
    record = json.loads((out / "index.jsonl").read_text())
    assert record["status"] == "ok" and record["views"] == 2
    assert {p.name for p in (out / "sphere.obj").iterdir()} >= {
        "front.png", "side.png", "cameras.json", "transforms.json"}
    assert not list(out.rglob("*.tmp"))


def test_a_local_batch_ends_at_once_with_its_one_line(tmp_path):
    """A batch on local workers ends as render does (its workers joined, its index
    written): the streams flushed, no teardown."""
    proc = _command(["batch", "nothing-here.obj", "-o", "out"], tmp_path)
    assert proc.returncode == 2
    assert proc.stdout == "before"
    assert "nothing-here.obj" in proc.stderr.strip().splitlines()[-1]


def test_both_entries_go_through_run(needs_gl, tmp_path):
    """``python -m phongview`` and the console script both end render at once."""
    from importlib.metadata import entry_points

    (script,) = entry_points(group="console_scripts", name="phongview")
    assert script.value == "phongview.cli.main:run"
    code = ("import atexit, runpy, sys; atexit.register(print, 'teardown ran'); "
            "sys.argv = ['phongview', 'render', '-q', '--size', '32x24', '-o', 'm.png']; "
            "runpy.run_module('phongview', run_name='__main__')")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout == "", proc.stdout + proc.stderr
    assert Image.open(tmp_path / "m.png").size == (32, 24)


def test_a_profiled_render_keeps_the_teardown_that_writes_the_profile(needs_gl, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cProfile", "-o", "prof.out", "-m",
                           "phongview", "render", "-q", "--size", "32x24", "-o", "p.png"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "prof.out").stat().st_size > 0


@pytest.mark.parametrize("shell", [
    "{cmd} >&-", "{cmd} 2>&- >&-",  # closed when Python starts: sys.stdout, sys.stderr None
    "{cmd} -v 2>&1 | head -c 1 >/dev/null; exit ${{PIPESTATUS[0]}}",  # a reader that leaves
])
def test_closed_standard_streams_stop_nothing(needs_gl, tmp_path, shell):
    """The image is the work; what is said about it goes where it can (a closed stderr had
    ended the render at its first message, and a closed one at startup made exit 1)."""
    cmd = f"{sys.executable} -m phongview render --size 32x24 -o out.png"
    proc = subprocess.run(["bash", "-c", shell.format(cmd=cmd)], cwd=tmp_path)
    assert proc.returncode == 0
    assert Image.open(tmp_path / "out.png").size == (32, 24)


def test_an_output_name_of_the_longest_length_is_written(needs_gl, tmp_path):
    name = "a" * 251 + ".png"  # 255 bytes: the temporary's name is cut to fit too
    assert main(["render", "--size", "32x24", "-o", str(tmp_path / name)]) == 0
    assert os.listdir(tmp_path) == [name]
