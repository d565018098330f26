"""The wheel: built offline from a copy of the sources, installed into a fresh venv, it carries
the hydra configs, the license and the console scripts, and its recipes run from any directory.

The fresh venv has no dependencies of its own: a ``.pth`` file puts the test environment's
site-packages on its path as plain entries, so their ``.pth`` files (the editable install's
finder among them) are not processed and ``dlam`` resolves to the installed wheel.
"""

from __future__ import annotations

import configparser
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest
from tiny_model import TINY_MODEL_SIZES

REPO = Path(__file__).resolve().parents[1]

SCRIPTS = {
    "dlam-collect": "dlam.recipes.collect:main",
    "dlam-pretrain": "dlam.recipes.pretrain:main",
    "dlam-evaluate": "dlam.recipes.evaluate:main",
    "dlam-compare": "dlam.recipes.compare:main",
    "dlam-label": "dlam.recipes.label:main",
    "dlam-train-policy": "dlam.recipes.train_policy:main",
    "dlam-evaluate-policy": "dlam.recipes.evaluate_policy:main",
    "dlam-results": "dlam.recipes.results:main",
    "dlam-demo": "dlam.recipes.demo:main",
    "dlam-bench": "dlam.bench.__main__:main",
    "dlam-experiment": "dlam.experiments.__main__:main",
}


def _env() -> dict[str, str]:
    env = {key: value for key, value in os.environ.items() if key != "PYTHONPATH"}
    env.update(
        OMP_NUM_THREADS="1",
        PIP_NO_INPUT="1",
        PIP_DISABLE_PIP_VERSION_CHECK="1",
        MUJOCO_GL=env.get("MUJOCO_GL", "osmesa"),
        PYOPENGL_PLATFORM=env.get("PYOPENGL_PLATFORM", "osmesa"),
    )
    return env


def _run(cmd: list[str | Path], *, cwd: Path, timeout: float = 180) -> subprocess.CompletedProcess:
    """Runs ``cmd``; a non-zero exit or a timeout fails the test with the command's output."""
    cmd = [str(part) for part in cmd]
    try:
        result = subprocess.run(
            cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired as err:
        stderr = err.stderr or b""  # bytes, whatever text= says
        stderr = stderr.decode(errors="replace") if isinstance(stderr, bytes) else stderr
        pytest.fail(f"{' '.join(cmd)} timed out after {timeout} s; stderr:\n{stderr[-5000:]}")
    if result.returncode != 0:
        pytest.fail(
            f"{' '.join(cmd)} exited with {result.returncode}\n"
            f"--- stdout (tail):\n{result.stdout[-3000:]}\n"
            f"--- stderr (tail):\n{result.stderr[-5000:]}"
        )
    return result


class Installed:
    def __init__(self, root: Path) -> None:
        self.root = root
        self.wheel: Path
        self.venv = root / "venv"
        self.bin = self.venv / "bin"
        self.python = self.bin / "python"
        self.cwd = root / "elsewhere"  # outside the checkout: nothing importable from here


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Installed:
    if os.name != "posix":
        pytest.skip("the venv layout below is the posix one")
    out = Installed(tmp_path_factory.mktemp("wheel"))
    src = out.root / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(REPO / name, src / name)
    shutil.copytree(
        REPO / "dlam", src / "dlam", ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
    )
    out.cwd.mkdir()
    # build offline: no isolation (setuptools from this env), no index
    dist = out.root / "dist"
    _run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index"]
        + ["-w", dist, src],
        cwd=out.root,
    )
    wheels = sorted(dist.glob("dlam-*.whl"))
    assert len(wheels) == 1, f"expected one dlam wheel in {dist}, got {wheels}"
    out.wheel = wheels[0]
    # a fresh venv without pip; this env's pip installs into it
    _run([sys.executable, "-m", "venv", "--without-pip", out.venv], cwd=out.root)
    install = ["install", "--no-deps", "--no-index", out.wheel]
    pip = pytest.importorskip("pip")
    if tuple(int(part) for part in pip.__version__.split(".")[:2]) >= (22, 3):
        _run([sys.executable, "-m", "pip", "--python", out.python, *install], cwd=out.root)
    else:
        _run([sys.executable, "-m", "pip", *install, "--prefix", out.venv], cwd=out.root)
    venv_site = Path(
        _run(
            [out.python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
            cwd=out.cwd,
        ).stdout.strip()
    )
    ours = [*site.getsitepackages(), sysconfig.get_path("purelib")]
    paths = list(dict.fromkeys(path for path in ours if Path(path).is_dir()))
    (venv_site / "_dlam_test_env.pth").write_text("".join(f"{path}\n" for path in paths))
    return out


def test_wheel_contents(installed: Installed) -> None:
    with zipfile.ZipFile(installed.wheel) as wheel:
        names = set(wheel.namelist())
        info = next(name.split("/")[0] for name in names if name.endswith(".dist-info/METADATA"))
        entry_points = wheel.read(f"{info}/entry_points.txt").decode()
        metadata = wheel.read(f"{info}/METADATA").decode()
    for name in ("dlam/configs/pretrain.yaml", "dlam/configs/model/dlam.yaml"):
        assert name in names, f"{name} is not in the wheel"
    # every module and config of the sources ships (a package without __init__.py would not)
    sources = {
        path.relative_to(REPO).as_posix()
        for path in (REPO / "dlam").rglob("*")
        if path.suffix in (".py", ".yaml") and "__pycache__" not in path.parts
    }
    missing = sorted(sources - names)
    assert not missing, f"files of dlam/ missing from the wheel: {missing}"
    assert f"{info}/licenses/LICENSE" in names, sorted(n for n in names if ".dist-info/" in n)
    assert "License-Expression: MIT" in metadata
    parser = configparser.ConfigParser()
    parser.read_string(entry_points)
    assert dict(parser["console_scripts"]) == SCRIPTS


def test_dlam_resolves_to_the_wheel(installed: Installed) -> None:
    code = "import dlam, dlam.recipes as r; print(dlam.__file__); print(r.CONFIG_DIR)"
    lines = _run([installed.python, "-c", code], cwd=installed.cwd).stdout.split()
    for line in lines:
        assert Path(line).resolve().is_relative_to(installed.venv.resolve()), (
            f"{line} is not in the fresh venv {installed.venv}: the installed wheel is not used"
        )
    for script in SCRIPTS:
        assert (installed.bin / script).is_file(), f"console script {script} not installed"


def test_console_script_prints_the_config(installed: Installed) -> None:
    result = _run([installed.bin / "dlam-pretrain", "--cfg", "job"], cwd=installed.cwd)
    for key in ("precision:", "model_size:", "trainer:"):
        assert key in result.stdout, f"{key!r} not in the printed config:\n{result.stdout}"


def test_smoke_pretraining_from_the_wheel(installed: Installed) -> None:
    run_dir = installed.root / "run"
    overrides = [
        "trainer=smoke",
        "trainer.steps=2",
        "trainer.checkpoint_every=2",
        "trainer.precision=fp32",
        "trainer.num_threads=1",
        f"output_dir={run_dir}",
        "data=synthetic",
        "data.num_episodes=8",
        "data.episode_length=16",
        "data.gap=3",
        *(f"model_size.{key}={value}" for key, value in TINY_MODEL_SIZES.items()),
    ]
    _run(
        [installed.python, "-m", "dlam.recipes.pretrain", *overrides],
        cwd=installed.cwd,
        timeout=300,
    )
    checkpoints = run_dir / "checkpoints"
    written = sorted(p.name for p in checkpoints.iterdir()) if checkpoints.is_dir() else []
    assert any((checkpoints / name).is_dir() for name in written), (
        f"no checkpoint directory under {checkpoints}: {written}"
    )
    assert not any(installed.cwd.iterdir()), "the run wrote into the working directory"
