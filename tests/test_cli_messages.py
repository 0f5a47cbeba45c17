"""What `pbr render` prints: warnings as `pbr: warning: FILE:LINE: <element>: message`, once
each and without Python's source lines; -q silences them, -v adds timings; errors name the
file, line, element and value (exit 2, nothing written); -o picks EXR or PNG by suffix."""
import io
import re
import warnings

import numpy as np
import pytest

from small_scene import run_pbr

SCENE = """<scene version="3.0.0">
    <sensor type="perspective">
        <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="12"/></film>
    </sensor>
    <emitter type="constant"/>
    <shape type="sphere">
        <bsdf type="roughconductor"><float name="alpha" value="{alpha}"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.5" y="0" z="0"/>
        <bsdf type="roughconductor"><float name="alpha" value="0"/></bsdf>
    </shape>
</scene>
"""
CLAMPED = ("<bsdf type=\"roughconductor\">: roughness 'alpha' = 0 is clamped to 0.0001; "
           "use the smooth model for a perfectly specular surface")


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "warn.xml"
    path.write_text(SCENE.format(alpha=0))
    return path


def lines(text):
    return [x for x in text.replace("\r", "\n").split("\n") if x.strip() and not x.startswith("render:")]


@pytest.mark.slow
def test_warnings_are_one_line_each_with_file_line_and_element(scene, tmp_path):
    r = run_pbr("render", scene, "--spp", 2, "-o", tmp_path / "out.exr")
    assert r.returncode == 0, r.stderr
    warned = [x for x in lines(r.stderr) if "warning" in x]
    assert warned == [f"pbr: warning: {scene}:8:10: {CLAMPED}", f"pbr: warning: {scene}:12:10: {CLAMPED}"]
    assert "UserWarning" not in r.stderr and "warnings.warn" not in r.stderr and ".py:" not in r.stderr


@pytest.mark.slow
def test_quiet_silences_warnings_and_verbose_gives_timings(scene, tmp_path):
    r = run_pbr("render", scene, "--spp", 2, "-o", tmp_path / "out.exr", "-q")
    assert r.returncode == 0 and r.stderr == "" and r.stdout == "", r.stderr
    r = run_pbr("render", scene, "--spp", 2, "-o", tmp_path / "out.exr", "-v")
    assert r.returncode == 0, r.stderr
    timings = [x for x in lines(r.stderr) if "warning" not in x]
    assert re.fullmatch(r"pbr: load \d+\.\d\d s \(BVH build \d+\.\d\d s\)", timings[0]), timings
    assert re.fullmatch(r"pbr: render \d+\.\d\d s, 1 pass \(the first, with the kernel's compilation, "
                        r"\d+\.\d\d s\), [0-9.e+-]+ M samples/s", timings[1]), timings
    assert re.fullmatch(r"pbr: write \d+\.\d\d s", timings[2]), timings


def test_the_hook_shows_each_text_once_and_nothing_when_quiet():
    from pbr.cli import WarningLines
    out = io.StringIO()
    hook = WarningLines(quiet=False)
    for text in ("a.xml:3: <bsdf>: one", "a.xml:3: <bsdf>: one", "a.xml:4: <bsdf>: two"):
        hook.show(UserWarning(text), UserWarning, "x.py", 1, file=out)
    assert out.getvalue() == "pbr: warning: a.xml:3: <bsdf>: one\npbr: warning: a.xml:4: <bsdf>: two\n"
    quiet = io.StringIO()
    WarningLines(quiet=True).show(UserWarning("x"), UserWarning, "x.py", 1, file=quiet)
    assert quiet.getvalue() == ""


def test_main_leaves_the_warning_machinery_as_it_found_it(scene, tmp_path):
    from pbr import cli
    before = warnings.showwarning
    assert cli.main(["render", str(scene), "--spp", "1", "-o", str(tmp_path / "o.exr"), "-q"]) == 0
    assert warnings.showwarning is before


@pytest.mark.slow
def test_errors_name_file_line_element_and_value(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text(SCENE.format(alpha=-0.5))
    out = tmp_path / "out.exr"
    r = run_pbr("render", bad, "--spp", 2, "-o", out)
    assert r.returncode == 2
    assert re.fullmatch(re.escape(f"pbr: error: {bad}:8:10: <bsdf type=\"roughconductor\">: roughness 'alpha' = ")
                        + r"\[-0\.5(, -0\.5)*\] must be >= 0\n", r.stderr), r.stderr
    assert not out.exists()


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".png", ".PNG", ".exr"])
def test_output_format_follows_the_suffix(scene, tmp_path, suffix):
    from pbr.image import read_image
    out = tmp_path / f"out{suffix}"
    r = run_pbr("render", scene, "--spp", 2, "-o", out, "-q")
    assert r.returncode == 0, r.stderr
    head = out.read_bytes()[:8]
    assert head == (b"\x89PNG\r\n\x1a\n" if suffix.lower() == ".png" else b"\x76\x2f\x31\x01" + head[4:])
    img = read_image(out)
    assert np.asarray(img).shape[:2] == (12, 16)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, "warn.xml"])


@pytest.mark.slow
def test_other_suffixes_are_refused(scene, tmp_path):
    r = run_pbr("render", scene, "-o", tmp_path / "out.jpg")
    assert r.returncode == 2
    assert r.stderr == f"pbr: error: output '{tmp_path / 'out.jpg'}' must end in .exr or .png\n"
