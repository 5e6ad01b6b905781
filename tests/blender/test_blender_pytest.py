"""tools/blender_pytest.py: pytest run inside Blender, through the bpy module here.

A Blender binary is simulated where there is none: a fake ``blender`` that runs the script the way
``--python`` does (``BPY_run_filepath``, reached through ``bpy.ops.script.python_file_run``), with
``sys.argv`` as Blender sets it and a ``sys.executable`` that can't import bpy, like Blender's
bundled Python."""
import importlib.util
import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUNNER = os.path.join(ROOT, "tools", "blender_pytest.py")
ENGINE_TEST = "tests/blender/test_engine.py::test_engine_is_in_the_dropdown"

PASSING = '''import sys

def test_bpy_inside_the_runner():
    import bpy
    assert sys.modules["__main__"].__file__.endswith("blender_pytest.py")
    assert bpy.app.version >= (5, 0, 0)
    print("BPY", bpy.app.version_string)
'''
FAILING = '''def test_wrong_answer():
    answer = 6 * 7
    assert answer == 41
'''
FAKE_BLENDER = '''import sys
import bpy
sys.argv = ["blender"] + sys.argv[1:]
sys.executable = {python!r}
bpy.ops.script.python_file_run(filepath=sys.argv[sys.argv.index("--python") + 1])
print("FAKE BLENDER: --python script returned without sys.exit")
'''
INSIDE_BLENDER = '''import runpy, sys, types
import bpy
sys.executable = {python!r}
sys.modules["bpy"] = types.SimpleNamespace(utils=bpy.utils, app=types.SimpleNamespace(
    binary_path={blender!r}, version_string=bpy.app.version_string))
sys.argv = ["blender", "-b", "--factory-startup", "--python", {runner!r}, "--", *{args!r}]
runpy.run_path({runner!r}, run_name="__main__")
'''


def run(cmd, tmp_path, cwd=ROOT, **env):
    home = tmp_path / "home"
    home.mkdir(exist_ok=True)
    full = {k: v for k, v in os.environ.items() if k != "BLENDER_USER_RESOURCES"}
    full.update(HOME=str(home), **env)
    res = subprocess.run(cmd, cwd=cwd, env=full, capture_output=True, text=True, timeout=120)
    return res.returncode, res.stdout + res.stderr


def pytest_opts(tmp_path):
    return ["-q", "-p", "no:cacheprovider", f"--basetemp={tmp_path / 'basetemp'}"]


@pytest.fixture
def tiny(tmp_path):
    d = tmp_path / "tiny"
    d.mkdir()
    (d / "test_passing.py").write_text(PASSING)
    (d / "test_failing.py").write_text(FAILING)
    return d


def test_arguments_after_double_dash():
    spec = importlib.util.spec_from_file_location("blender_pytest", RUNNER)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    blender = ["blender", "-b", "--factory-startup", "--python", "tools/blender_pytest.py"]
    assert mod.pytest_args(blender + ["--", "tests", "-x", "-k", "sg"], True) == ["tests", "-x", "-k", "sg"]
    assert mod.pytest_args(blender, True) == [os.path.join(ROOT, "tests")]
    assert mod.pytest_args(["tools/blender_pytest.py", "--", "tests/core", "-q"], False) == ["tests/core", "-q"]
    assert mod.pytest_args(["tools/blender_pytest.py", "tests/core"], False) == ["tests/core"]


def test_passing_test_exits_0_with_bpy_importable(tiny, tmp_path):
    rc, out = run([sys.executable, RUNNER, "--", str(tiny / "test_passing.py"), "-s", *pytest_opts(tmp_path)],
                  tmp_path, cwd=tmp_path)
    assert rc == 0, out
    assert "1 passed" in out and "BPY 5." in out, out
    assert "the bpy module under" in out


def test_failing_test_exits_1_and_shows_the_failure(tiny, tmp_path):
    rc, out = run([sys.executable, RUNNER, "--", str(tiny / "test_failing.py"), *pytest_opts(tmp_path)],
                  tmp_path, cwd=tmp_path)
    assert rc == 1, out
    assert "1 failed" in out and "assert 42 == 41" in out, out


def test_files_of_the_suite(tmp_path):
    """tests/core/test_numerics.py, and an extension test: the runner mustn't start bpy before
    tests/blender/conftest.py has set its throw-away BLENDER_USER_RESOURCES."""
    rc, out = run([sys.executable, RUNNER, "--", "tests/core/test_numerics.py", ENGINE_TEST,
                   *pytest_opts(tmp_path)], tmp_path)
    assert rc == 0, out
    assert re.search(r"\b7 passed\b", out) and "failed" not in out, out
    assert not list((tmp_path / "home").rglob("vsgl*")), "the zip went into the user's own Blender"


@pytest.mark.parametrize("case", ["engine", "failing"])
def test_inside_a_simulated_blender_binary(case, tiny, tmp_path):
    """The runner restarts "Blender" with a throw-away BLENDER_USER_RESOURCES, builds the zip itself
    (sys.executable has no bpy), passes pytest's exit status back and leaves the user folder alone."""
    no_bpy = tmp_path / "python-without-bpy"
    no_bpy.write_text(f'#!/bin/sh\nexec "{sys.executable}" -S "$@"\n')
    no_bpy.chmod(0o755)
    assert subprocess.run([str(no_bpy), "-c", "import bpy"], capture_output=True).returncode != 0
    fake = tmp_path / "fake_blender.py"
    fake.write_text(FAKE_BLENDER.format(python=str(no_bpy)))
    blender = tmp_path / "blender"
    blender.write_text(f'#!/bin/sh\nexec "{sys.executable}" "{fake}" "$@"\n')
    blender.chmod(0o755)
    args = ([ENGINE_TEST, "-s"] if case == "engine" else [str(tiny / "test_failing.py")]) + pytest_opts(tmp_path)
    code = INSIDE_BLENDER.format(python=str(no_bpy), blender=str(blender), runner=RUNNER, args=args)
    rc, out = run([sys.executable, "-c", code], tmp_path)

    folder = re.search(r"restarting Blender with BLENDER_USER_RESOURCES=(\S+)", out)
    assert folder, out
    assert not os.path.exists(folder.group(1)), "the throw-away user folder is left behind"
    assert "returned without sys.exit" not in out, out
    if case == "engine":
        assert rc == 0, out
        assert "1 passed" in out and re.search(r"built \S+vsgl-[\d.]+\.zip in-process", out), out
    else:
        assert rc == 1, out
        assert "1 failed" in out and "assert 42 == 41" in out, out
    assert not list((tmp_path / "home").rglob("vsgl*")), "the zip went into the user's own Blender"
