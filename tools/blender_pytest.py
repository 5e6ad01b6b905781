"""Run the project's pytest suite inside Blender 5: a Blender binary or the bpy module.

In a Blender binary (its bundled Python is ``sys.executable``), from the repository root:

    blender -b --factory-startup --python tools/blender_pytest.py -- tests [pytest args…]

Through the bpy module (``pip install bpy==5.0.1``, the only Blender on CI):

    .venv/bin/python tools/blender_pytest.py -- tests/core -q

Everything after ``--`` goes to ``pytest.main`` (with nothing there: the repository's tests/),
and Blender or Python exits with pytest's status: 0 passed, 1 some failed, 2 interrupted,
3 internal error, 4 usage error, 5 no tests collected. Which case applies is told by whether
bpy was already imported when this script started: Blender runs ``--python`` scripts with bpy
loaded, a plain Python has not imported it yet (and this script doesn't, see below).

What it does beyond ``pytest.main``:

* pytest missing (a fresh Blender has none): installs it once, with
  ``sys.executable -m pip install --target``, into Blender's user modules folder
  ``bpy.utils.user_resource('SCRIPTS', path='modules')``, which goes on ``sys.path``.
* tests/blender/conftest.py points BLENDER_USER_RESOURCES at a throw-away folder before bpy
  starts, so the built zip is installed there and never into the user's own Blender. A Blender
  binary has started before any script runs, and a later change of that variable leaves
  ``bl_ext.user_default`` on the old folder (the freshly installed extension then fails to
  import), so inside a binary with BLENDER_USER_RESOURCES unset the runner starts Blender once
  more, with the same arguments and the variable set to a throw-away folder (removed after).
  Through the bpy module it must not import bpy before conftest.py has set the variable, and it
  doesn't.
* conftest.py builds the extension zip by running ``sys.executable tools/build_extension.py``,
  which imports bpy: Blender's bundled Python can't. When ``sys.executable`` can't import bpy,
  the runner supplies conftest.py's session fixture ``extension_zip`` itself, building the same
  zip with tools/build_extension.py in this process.
* ``sys.path`` as under ``python -m pytest``: the working directory first, not tools/.
"""
import contextlib
import importlib
import io
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOLS = os.path.join(ROOT, "tools")
SITE_ENV = "VSGL_PYTEST_SITE"   # the folder pytest came from, for the restarted Blender


def say(msg):
    print(f"blender_pytest: {msg}", flush=True)


def pytest_args(argv, inside_blender):
    """The arguments after ``--``; through a plain Python all of them when there is no ``--``."""
    if "--" in argv:
        args = argv[argv.index("--") + 1:]
    else:
        args = [] if inside_blender else argv[1:]
    return args or [os.path.join(ROOT, "tests")]


def user_modules_dir():
    if "bpy" in sys.modules:
        return sys.modules["bpy"].utils.user_resource("SCRIPTS", path="modules", create=True)
    # bpy not started yet: ask a child, so that here it starts only once conftest.py set its folder
    code = "import bpy; print(bpy.utils.user_resource('SCRIPTS', path='modules', create=True))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return out.stdout.strip().splitlines()[-1]


def import_pytest():
    importlib.invalidate_caches()
    try:
        import pytest
        return pytest
    except ImportError:
        return None


def ensure_pytest():
    """pytest, installed into Blender's user modules folder on first use."""
    site = os.environ.get(SITE_ENV)
    if site and site not in sys.path:
        sys.path.append(site)
    pytest = import_pytest()
    if pytest is not None:
        return pytest
    site = user_modules_dir()
    if site not in sys.path:
        sys.path.append(site)
    pytest = import_pytest()
    if pytest is not None:
        return pytest
    say(f"pytest not found; installing it into {site} (first use only)")
    if subprocess.run([sys.executable, "-m", "pip", "--version"], capture_output=True).returncode != 0:
        say(f"{sys.executable} has no pip; bootstrapping it with ensurepip")
        subprocess.run([sys.executable, "-m", "ensurepip"], check=True)
    subprocess.run([sys.executable, "-m", "pip", "install", "--disable-pip-version-check",
                    "--target", site, "pytest"], check=True)
    pytest = import_pytest()
    if pytest is None:
        raise SystemExit(f"blender_pytest: pytest still not importable from {site}")
    say(f"installed pytest {pytest.__version__} into {site}")
    return pytest


def restart_with_throwaway_user_folder(binary, pytest):
    """Run this same Blender command again with BLENDER_USER_RESOURCES set from the start."""
    folder = tempfile.mkdtemp(prefix="vsgl_test_user_")
    env = dict(os.environ, BLENDER_USER_RESOURCES=folder,
               **{SITE_ENV: os.path.dirname(os.path.dirname(os.path.abspath(pytest.__file__)))})
    say(f"restarting Blender with BLENDER_USER_RESOURCES={folder} (a throw-away user folder; "
        "tests/blender/conftest.py needs it set before Blender starts)")
    try:
        return subprocess.run([binary, *sys.argv[1:]], env=env).returncode
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def python_imports_bpy(python):
    code = "import importlib.util, sys; sys.exit(importlib.util.find_spec('bpy') is None)"
    try:
        return subprocess.run([python, "-c", code], capture_output=True).returncode == 0
    except OSError:
        return False


def build_extension_zip(out_dir):
    """tools/build_extension.py --output OUT_DIR in this process; returns the zip's path."""
    if TOOLS not in sys.path:
        sys.path.insert(0, TOOLS)
    import build_extension
    saved, sys.argv = sys.argv, ["build_extension.py", "--output", str(out_dir)]
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            build_extension.main()
    finally:
        sys.argv = saved
    return buf.getvalue().strip().splitlines()[-1]


def zip_plugin(pytest):
    class InProcessExtensionZip:
        """Provides tests/blender/conftest.py's session fixture ``extension_zip`` (the same zip,
        built in this process) where its ``sys.executable`` subprocess can't import bpy."""
        zip = None

        @pytest.hookimpl(tryfirst=True)
        def pytest_fixture_setup(self, fixturedef, request):
            if fixturedef.argname != "extension_zip":
                return None
            if self.zip is None:
                self.zip = build_extension_zip(request.getfixturevalue("tmp_path_factory").mktemp("dist"))
                say(f"built {self.zip} in-process")
            # what pytest's own pytest_fixture_setup does with a value: cache it for its scope
            fixturedef.cached_result = (self.zip, fixturedef.cache_key(request), None)
            return self.zip

    return InProcessExtensionZip()


def main(argv=None):
    argv = sys.argv if argv is None else argv
    inside = "bpy" in sys.modules          # Blender runs --python scripts with bpy loaded
    binary = sys.modules["bpy"].app.binary_path if inside else ""   # "" for the bpy module
    args = pytest_args(argv, inside)
    pytest = ensure_pytest()
    if binary and not os.environ.get("BLENDER_USER_RESOURCES"):
        return restart_with_throwaway_user_folder(binary, pytest)
    if inside and not binary and not os.environ.get("BLENDER_USER_RESOURCES"):
        say("bpy was imported before this script: tests/blender/conftest.py's throw-away "
            "BLENDER_USER_RESOURCES comes too late for it (set it before importing bpy)")
    if sys.path and os.path.abspath(sys.path[0] or os.curdir) == TOOLS:
        sys.path.pop(0)
    sys.path.insert(0, os.getcwd())
    plugins = []
    if not python_imports_bpy(sys.executable):
        say(f"{sys.executable} can't import bpy (Blender's bundled Python): "
            "the extension zip for tests/blender is built in-process")
        plugins.append(zip_plugin(pytest))
    where = (f"Blender {sys.modules['bpy'].app.version_string} ({binary})" if binary
             else f"the bpy module under {sys.executable}")
    say(f"pytest {pytest.__version__} in {where}: pytest.main({args})")
    return int(pytest.main(args, plugins=plugins))


if __name__ == "__main__":
    sys.exit(main())
