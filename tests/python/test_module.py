"""The Python module against the CLI it wraps, and against closed forms.

Run by ctest (Python.Module) with PYTHONPATH=build/python and SHADELAB_EXE, the program.
"""
import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import shadelab

EXE = os.environ.get("SHADELAB_EXE", "build/shadelab")
SOURCE = os.environ.get("SHADELAB_SOURCE_DIR", ".")


def scene_path(name):
    return os.path.join(SOURCE, "scenes", name)


def cli(*args):
    return subprocess.run([EXE, *args], capture_output=True, text=True)


PLANE = """ambient = [0.2, 0.3, 0.4]
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
fov_y = 30
[image]
width = 33
height = 33
[render]
shading = "flat"
[materials.m]
ka = [0.5, 0.6, 0.7]
kd = [0.3, 0.4, 0.5]
ks = [0, 0, 0]
[[lights]]
type = "directional"
direction = [0, 0, -1]
intensity = [0.9, 0.8, 0.7]
[[objects]]
shape = "plane"
size = 100
rotate = [90, 0, 0]
material = "m"
"""


def test_the_array_is_the_cli_exr(tmp_path):
    """render()'s array, written by write(), is the CLI's EXR byte for byte: the same pixels."""
    for core, shading, spp in [("raycast", "phong", 1), ("scanline", "gouraud", 4)]:
        exr = tmp_path / f"cli_{core}.exr"
        args = [scene_path("teapot.toml"), "--core", core, "--shading", shading, "--spp", str(spp),
                "--width", "96", "--height", "64", "-q", "-o", str(exr)]
        assert cli("render", *args).returncode == 0
        image = shadelab.render(shadelab.load(scene_path("teapot.toml")), core=core,
                                shading=shading, spp=spp, width=96, height=64)
        assert image.shape == (64, 96, 3) and image.dtype == np.float32
        mine = tmp_path / f"py_{core}.exr"
        shadelab.write(str(mine), image)
        assert mine.read_bytes() == exr.read_bytes()
        assert image.max() > 0.1  # the teapot is there


def test_a_model_file_is_framed_as_the_cli_frames_it(tmp_path):
    model = os.path.join(SOURCE, "scenes", "models", "bunny.off")
    exr = tmp_path / "cli.exr"
    assert cli("render", model, "--width", "80", "--height", "120", "-q", "-o", str(exr)).returncode == 0
    image = shadelab.render(shadelab.load(model), width=80, height=120)
    mine = tmp_path / "py.exr"
    shadelab.write(str(mine), image)
    assert mine.read_bytes() == exr.read_bytes()


def test_normals_and_crease_are_the_cli_flags(tmp_path):
    """normals= and crease= change the picture as --normals and --crease do, and are refused in
    the flags' words."""
    model = os.path.join(SOURCE, "scenes", "models", "fandisk.off")
    scene = shadelab.load(model)
    images = {}
    for normals, crease in [(None, None), ("area", 20.0), ("auto", 180.0)]:
        exr = tmp_path / f"cli_{normals}_{crease}.exr"
        flags = (["--normals", normals] if normals else []) + (["--crease", str(crease)] if crease else [])
        assert cli("render", model, *flags, "--width", "64", "--height", "48", "-q", "-o",
                   str(exr)).returncode == 0
        image = shadelab.render(scene, normals=normals, crease=crease, width=64, height=48)
        mine = tmp_path / f"py_{normals}_{crease}.exr"
        shadelab.write(str(mine), image)
        assert mine.read_bytes() == exr.read_bytes(), (normals, crease)
        images[(normals, crease)] = image
    # The default keeps the part's creases; 180° smooths them away: the pictures differ.
    assert np.abs(images[(None, None)] - images[("auto", 180.0)]).max() > 0.05
    with pytest.raises(ValueError, match=re.escape(
            "--normals: must be one of 'average', 'area', 'angle', 'file' or 'auto', not 'flat'")):
        shadelab.render(scene, normals="flat")
    with pytest.raises(ValueError, match=re.escape("--crease: must be a finite number from 0 to 180")):
        shadelab.render(scene, crease=200.0)


def test_the_view_keywords_are_the_cli_flags(tmp_path):
    """azimuth, elevation, up, background, shadows and ground render as their flags do; an
    unknown keyword is a TypeError naming the nearest; __version__ is --version's."""
    model = os.path.join(SOURCE, "scenes", "models", "fandisk.off")
    exr = tmp_path / "cli.exr"
    flags = ["--azimuth", "120", "--elevation", "30", "--up", "+z", "--background", "0.2,0.3,0.4",
             "--shadows", "--ground"]
    assert cli("render", model, *flags, "--width", "64", "--height", "48", "-q", "-o",
               str(exr)).returncode == 0
    image = shadelab.render(shadelab.load(model), width=64, height=48, azimuth=120.0,
                            elevation=30.0, up="+z", background=(0.2, 0.3, 0.4), shadows=True,
                            ground=True)
    mine = tmp_path / "py.exr"
    shadelab.write(str(mine), image)
    assert mine.read_bytes() == exr.read_bytes()
    with pytest.raises(TypeError, match=re.escape(
            "render() got an unexpected keyword argument 'azimut' (did you mean 'azimuth'?)")):
        shadelab.render(shadelab.load(model), azimut=10.0)
    with pytest.raises(ValueError, match=re.escape("--background: three numbers R,G,B from 0 to 1")):
        shadelab.compare(shadelab.load(model), background=(1.0, 1.0))
    version = cli("--version").stdout.split()[1]
    assert shadelab.__version__ == version


def test_write_refuses_what_is_not_a_linear_rgb_image(tmp_path):
    """An 8-bit array (display codes) and an array of another shape are refused, saying what
    write() wants; nothing is written."""
    out = tmp_path / "x.png"
    with pytest.raises(ValueError, match=re.escape(
            "write(): an image of linear float values (float32, as render returns), not uint8")):
        shadelab.write(str(out), np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(ValueError, match=re.escape(
            "an image is an array of shape (H, W, 3), linear RGB, not (4, 4, 1)")):
        shadelab.write(str(out), np.zeros((4, 4, 1), np.float32))
    assert not out.exists()
    shadelab.write(str(out), np.full((4, 4, 3), 0.5, np.float64))  # float64 is converted
    assert out.exists()


def test_a_scenes_warnings_are_python_warnings(tmp_path):
    """A material library that cannot be read is a UserWarning naming it, as the CLI's warning
    line does, and stays in scene.warnings; warnings' filters make it an error."""
    (tmp_path / "tri.obj").write_text("mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path = str(tmp_path / "tri.obj")
    with pytest.warns(UserWarning, match="missing.mtl") as seen:
        scene = shadelab.load(path)
    assert [str(w.message) for w in seen] == scene.warnings
    run = cli("info", path)
    assert scene.warnings[0] in run.stdout + run.stderr
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(UserWarning):
            shadelab.load(path)


def test_bad_input_raises_the_located_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[image]\nwidth = 64\nheight = -3\n")
    run = cli("info", str(bad))
    assert run.returncode == 2
    expected = run.stderr.strip().removeprefix("shadelab: error: ")
    assert re.match(re.escape(str(bad)) + r":3:\d+: ", expected)
    with pytest.raises(ValueError) as e:
        shadelab.load(str(bad))
    assert str(e.value) == expected
    # A keyword is refused in the words the CLI refuses its flag in.
    run = cli("render", "--shading", "glossy", "-o", str(tmp_path / "x.png"))
    assert run.returncode == 2
    assert "--shading: must be one of 'flat', 'gouraud' or 'phong', not 'glossy'" in run.stderr
    with pytest.raises(ValueError, match=r"^--shading: must be one of 'flat', 'gouraud' or "
                                         r"'phong', not 'glossy'$"):
        shadelab.render(shadelab.load(scene_path("default.toml")), shading="glossy")
    with pytest.raises(ValueError, match=r"no such file"):
        shadelab.load(str(tmp_path / "missing.obj"))


def test_compare_gives_the_figures_of_compare_stats(tmp_path):
    stats = tmp_path / "c.json"
    args = [scene_path("spheres.toml"), "--shading", "gouraud", "--width", "96", "--height", "64",
            "-q", "--stats", str(stats)]
    run = cli("compare", *args)
    assert run.returncode in (0, 1), run.stderr
    j = json.loads(stats.read_text())
    got, heat, bar = shadelab.compare(shadelab.load(scene_path("spheres.toml")), shading="gouraud",
                                      width=96, height=64, heatmap=True)
    # compare --stats's keys, exactly and in its order; every figure the same (the times apart).
    assert list(got) == list(j)
    for key in j:
        if key not in ("a", "b"):
            assert got[key] == j[key], key
    assert list(got["a"]) == list(j["a"])
    # The map at the images' size; its bar apart: 32 rows of a 1-pixel font, white at its right.
    assert heat.shape == (64, 96, 3) and heat.dtype == np.float32
    assert bar.shape == (32, 96, 3)
    row = bar[4]  # inside the bar (rows 2 to 9)
    lit = np.nonzero(row.max(axis=1) > 0)[0]
    assert (row[lit[-1]] == 1).all() and row[lit[0]][0] == pytest.approx(0.3)
    assert got["a"]["core"] == "raycast" and got["b"]["core"] == "scanline"


def test_compare_draws_its_heat_map_to_the_scale_asked():
    """diff_scale takes compare --diff-scale's values: on a log scale more pixels show their
    error than on the linear one (whose floor is 1 % of the scale, not 0.1 %); a value the flag
    refuses is a ValueError in its words."""
    scene = shadelab.load(scene_path("spheres.toml"))
    kw = dict(shading="gouraud", b="reference", width=96, height=64, heatmap=True, fail=0)
    _, linear, _ = shadelab.compare(scene, **kw)
    _, log, bar = shadelab.compare(scene, diff_scale="log", **kw)
    _, fixed, _ = shadelab.compare(scene, diff_scale=1e6, **kw)

    def shown(m):  # pixels in colour: the scene's are grey
        return int(((m[..., 0] != m[..., 2]) | (m[..., 1] != m[..., 2])).sum())

    assert shown(log) > shown(linear) > shown(fixed) == 0
    assert bar.shape == (32, 96, 3)
    for bad, words in ((0, "must be a finite number"), ("lg", "did you mean 'log'"),
                       ("log:x", "must be a finite number")):
        with pytest.raises(ValueError, match=f"^diff_scale: .*{words}"):
            shadelab.compare(scene, diff_scale=bad, **kw)


def test_progress_is_told_to_a_callback_that_can_stop_the_call():
    """progress= gets (stage, fraction): each stage's fractions rise to 1, compare's stages are
    its two cores in order; a callback that raises stops a long render soon, and its exception
    is raised; a value that is not callable is a TypeError."""
    scene = shadelab.load(scene_path("teapot.toml"))
    told = []
    shadelab.render(scene, width=1280, height=720, spp=4, repeat=3,
                    progress=lambda stage, f: told.append((stage, f)))
    assert told[-1] == ("raycast", 1.0)
    assert {s for s, _ in told} == {"raycast"}
    fractions = [f for _, f in told]
    assert fractions == sorted(fractions) and 0 < fractions[0]
    told.clear()
    shadelab.compare(scene, width=320, height=180, progress=lambda stage, f: told.append((stage, f)))
    ends = [s for s, f in told if f == 1.0]
    assert ends == ["raycast", "scanline"]

    class Stop(Exception):
        pass

    def stop(stage, fraction):
        raise Stop(f"{stage} at {fraction}")

    start = time.monotonic()
    with pytest.raises(Stop):  # 16 spp at 4K with the reference core: minutes, unstopped
        shadelab.render(scene, core="reference", width=3840, height=2160, spp=16, progress=stop)
    assert time.monotonic() - start < 20
    with pytest.raises(TypeError, match=r"^progress: a callable taking \(stage, fraction\), not int$"):
        shadelab.render(scene, progress=3)


def test_a_sweep_of_two_points(tmp_path):
    rows = shadelab.sweep(shadelab.load(scene_path("sphere.toml")), tessellation=[8],
                          shading=["flat", "gouraud"], core=["scanline"], spp=[1], width=64,
                          height=48, repeat=1, reference_spp=4)
    assert [r["shading"] for r in rows] == ["flat", "gouraud"]
    out = tmp_path / "sw"
    assert cli("sweep", scene_path("sphere.toml"), "--tessellation", "8", "--shading",
               "flat,gouraud", "--core", "scanline", "--spp", "1", "--width", "64", "--height",
               "48", "--repeat", "1", "--reference-spp", "4", "-q", "-o", str(out)).returncode == 0
    header = (out / "sweep.csv").read_text().splitlines()[0].split(",")
    assert list(rows[0].keys()) == header
    cli_rows = [line.split(",") for line in (out / "sweep.csv").read_text().splitlines()[1:]]
    for mine, theirs in zip(rows, cli_rows):
        assert mine["rmse"] == pytest.approx(float(theirs[header.index("rmse")]), rel=1e-8)  # the CSV prints 9 significant digits
        assert mine["rmse"] > 0 and mine["triangles"] == int(theirs[header.index("triangles")])


def test_a_light_changed_from_python_changes_the_pixel_as_the_model_says(tmp_path):
    """A plane facing the eye under a directional light: ka·Ia + kd·I·cos θ at every pixel."""
    path = tmp_path / "plane.toml"
    path.write_text(PLANE)
    scene = shadelab.load(str(path))
    ka, kd, ia = np.array([0.5, 0.6, 0.7]), np.array([0.3, 0.4, 0.5]), np.array([0.2, 0.3, 0.4])
    centre = lambda image: image[16, 16].astype(np.float64)
    assert centre(shadelab.render(scene)) == pytest.approx(ka * ia + kd * [0.9, 0.8, 0.7], abs=1e-6)
    theta = math.radians(50)
    light = scene.lights[0]
    light.direction = (-math.sin(theta), 0, -math.cos(theta))
    light.intensity = (1.0, 0.5, 0.25)
    expected = ka * ia + kd * np.array([1.0, 0.5, 0.25]) * math.cos(theta)
    assert centre(shadelab.render(scene)) == pytest.approx(expected, abs=1e-6)
    # The object's material, changed from Python: kd doubled.
    material = scene.objects[0].material
    material.kd = tuple(2 * kd)
    scene.objects[0].material = material
    expected = ka * ia + 2 * kd * np.array([1.0, 0.5, 0.25]) * math.cos(theta)
    assert centre(shadelab.render(scene)) == pytest.approx(expected, abs=1e-6)
    # A copy is changed apart from the scene it was made from.
    other = scene.copy()
    other.ambient = (0, 0, 0)
    assert centre(shadelab.render(scene)) == pytest.approx(expected, abs=1e-6)


def test_the_camera_and_the_size_change_from_python():
    scene = shadelab.load(scene_path("default.toml"))
    scene.width, scene.height = 40, 30
    assert shadelab.render(scene).shape == (30, 40, 3)
    scene.camera.eye = (0, 0, 1000)  # far away: the objects shrink to a few pixels
    far = shadelab.render(scene)
    assert (far.sum(axis=2) > 0.5).sum() < 20
    with pytest.raises(ValueError, match="fov_y=200"):
        scene.camera.fov_y = 200


def test_python_keeps_its_floating_point_mode():
    """The library flushes denormals to zero while it renders; Python's thread gets its mode back."""
    tiny = np.float64(5e-324)  # the smallest subnormal double
    shadelab.render(shadelab.load(scene_path("default.toml")), width=32, height=32)
    assert tiny * np.float64(1.0) == tiny and tiny > 0
    assert np.finfo(np.float64).smallest_subnormal > 0


def test_the_gil_is_released_while_rendering():
    scene = shadelab.load(scene_path("teapot.toml"))
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    shadelab.render(scene, width=640, height=480, repeat=4)
    done.set()
    t.join()
    assert len(ticks) > 5


def test_ctrl_c_interrupts_a_long_render():
    scene = shadelab.load(scene_path("teapot.toml"))
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        shadelab.render(scene, core="reference", width=1280, height=720, spp=16, repeat=50)
    assert time.monotonic() - start < 20


def test_the_docs_example_runs(tmp_path):
    """docs/python.md's example, run as the script it is, from the repository's root."""
    text = open(os.path.join(SOURCE, "docs", "python.md")).read()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    env = dict(os.environ, MPLBACKEND="Agg", OUT=str(tmp_path))
    run = subprocess.run([sys.executable, "-c", code], cwd=SOURCE, env=env, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "samples agree" in run.stdout
    for name in ("error_vs_time.png", "teapot.png", "heatmap.png"):
        assert (tmp_path / name).stat().st_size > 1000, name


# --- Hostile input: every function and setter given wrong types, None, NaN, negative and huge
# values raises TypeError, ValueError or MemoryError, never crashes the interpreter, hangs or
# renders NaN.

def test_none_for_a_scene_is_a_type_error():
    for call in (shadelab.render, shadelab.compare, shadelab.sweep):
        with pytest.raises(TypeError):
            call(None)


def test_every_sweep_argument_is_checked_as_the_cli_checks_its_flag(tmp_path):
    scene = shadelab.load(scene_path("sphere.toml"))
    cases = [
        (dict(tessellation=[-1]), "--tessellation: must be an integer from 2 to 4096, not '-1'"),
        (dict(tessellation=[0]), "--tessellation: must be an integer from 2 to 4096, not '0'"),
        (dict(tessellation=[1]), "--tessellation: must be an integer from 2 to 4096, not '1'"),
        (dict(tessellation=[]), "--tessellation: an empty list"),
        (dict(spp=[0]), "--spp: must be a perfect square from 1 to 256 (1, 4, 9, 16, …), not '0'"),
        (dict(repeat=0), "--repeat: must be an integer from 1 to 1000, not '0'"),
        (dict(reference_spp=0), "--reference-spp: must be a perfect square from 1 to 256"),
        (dict(reference_spp=-1), "--reference-spp: must be a perfect square from 1 to 256"),
        (dict(core=["reference"]), "--core: must be one of 'raycast' or 'scanline'"),
        (dict(shading=["glossy"]), "--shading: must be one of"),
        (dict(width=0), "--width: must be an integer from 1 to 16384, not '0'"),
        (dict(threads=-1), "--threads: must be an integer from 0 to 1024, not '-1'"),
    ]
    for kwargs, message in cases:
        with pytest.raises(ValueError) as e:
            shadelab.sweep(scene, **kwargs)
        assert str(e.value).startswith(message), (kwargs, str(e.value))
    # The CLI's own words for the same flag.
    run = cli("sweep", scene_path("sphere.toml"), "--tessellation", "1", "-o", str(tmp_path / "s"))
    assert run.returncode == 2
    assert "--tessellation: must be an integer from 2 to 4096, not '1'" in run.stderr


def test_every_setter_refuses_what_the_scene_reader_refuses():
    scene = shadelab.load(scene_path("default.toml"))
    nan, big = float("nan"), 1e39
    light, obj, cam = scene.lights[0], scene.objects[0], scene.camera
    cases = [
        (lambda: setattr(scene, "ambient", (nan, 0, 0)), "ambient=(nan, 0, 0): must hold finite numbers"),
        (lambda: setattr(scene, "ambient", (-1, 0, 0)), "ambient=(-1, 0, 0): must be ≥ 0"),
        (lambda: setattr(scene, "ambient", (big, 0, 0)), "must be at most 3.4e38 (a float's range)"),
        (lambda: setattr(light, "intensity", (big, 1, 1)), "intensity=(1e+39, 1, 1): must be at most"),
        (lambda: setattr(light, "position", (nan, 1, 1)), "position=(nan, 1, 1): must hold finite"),
        (lambda: setattr(light, "direction", (0, 0, 0)), "direction=(0, 0, 0): must not be zero"),
        (lambda: setattr(cam, "up", (0, 0, 0)), "up=(0, 0, 0): must not be zero"),
        (lambda: setattr(cam, "eye", (0, math.inf, 0)), "eye=(0, inf, 0): must hold finite numbers"),
        (lambda: setattr(cam, "fov_y", nan), "fov_y=nan"),
        (lambda: setattr(obj, "scale", (1, 0, 1)), "scale=(1, 0, 1): must not be zero"),
        (lambda: setattr(obj, "translate", (nan, 0, 0)), "translate=(nan, 0, 0): must hold finite"),
        (lambda: shadelab.Material(kd=(-1, 0, 0)), "kd=(-1, 0, 0): must be ≥ 0"),
        (lambda: shadelab.Material(ns=-5), "ns=-5: must be ≥ 0 (and at most 1e6)"),
        (lambda: setattr(shadelab.Material(), "ks", (nan, 0, 0)), "ks=(nan, 0, 0): must hold finite"),
    ]
    for set_it, message in cases:
        with pytest.raises(ValueError) as e:
            set_it()
        assert message in str(e.value), str(e.value)


def test_compare_refuses_a_nan_threshold_and_fails_on_nan_pixels():
    scene = shadelab.load(scene_path("default.toml"))
    for kwargs, message in [(dict(fail=float("nan")), "--fail: must be a finite number ≥ 0"),
                            (dict(fail_percent=101), "--failpercent: must be a finite number from 0 to 100"),
                            (dict(a="glossy"), "--a: must be one of")]:
        with pytest.raises(ValueError) as e:
            shadelab.compare(scene, width=8, height=8, **kwargs)
        assert str(e.value).startswith(message), str(e.value)


def test_wrong_types_none_nan_and_huge_values_raise_and_never_crash(tmp_path):
    """Each entry point and setter with values of every wrong kind: only TypeError, ValueError or
    MemoryError come back."""
    scene = shadelab.load(scene_path("default.toml"))
    values = [None, "x", float("nan"), float("inf"), -1, 0, -(2**40), 2**62, 1e39, (1, 2), [],
              (float("nan"),) * 3, (1e39,) * 3, (-1,) * 3, (0,) * 3, object()]
    calls = []
    for key in ["core", "shading", "width", "height", "spp", "threads", "interp", "specular",
                "repeat"]:
        calls.append(lambda v, k=key: shadelab.render(scene, width=16, height=16, **{k: v})
                     if k not in ("width", "height") else shadelab.render(scene, **{k: v}))
    for key in ["a", "b", "shading", "width", "spp", "fail", "fail_percent"]:
        calls.append(lambda v, k=key: shadelab.compare(scene, width=16, height=16, **{k: v}))
    for key in ["tessellation", "spp", "shading", "core", "repeat", "reference_spp", "width"]:
        # The rest small, so that a value it takes sweeps in a moment.
        small = dict(tessellation=[4], shading=["flat"], core=["raycast"], spp=[1], repeat=1,
                     reference_spp=1, width=16, height=16)
        calls.append(lambda v, k=key, small=small: shadelab.sweep(scene, **{**small, k: v}))
    for target, names in [(scene, ["width", "height", "ambient"]),
                          (scene.camera, ["eye", "look_at", "up", "fov_y"]),
                          (scene.lights[0], ["position", "direction", "intensity"]),
                          (scene.objects[0], ["translate", "rotate", "scale", "material"])]:
        calls += [lambda v, t=target, n=name: setattr(t, n, v) for name in names]
    calls += [lambda v: shadelab.load(v),
              lambda v: shadelab.write(v if not isinstance(v, str) else str(tmp_path / v),
                                       np.zeros((2, 2, 3))),
              lambda v: shadelab.write(str(tmp_path / "x.png"), v), lambda v: shadelab.Material(ns=v)]
    for call in calls:
        for v in values:
            try:
                result = call(v)
            except (TypeError, ValueError, MemoryError):
                continue
            if isinstance(result, np.ndarray):
                assert np.isfinite(result).all(), (call, v)
        scene = shadelab.load(scene_path("default.toml"))
