"""A GL back end that cannot start (libosmesa6 missing, no EGL driver) gives a clear error.

The missing library is simulated: ``mujoco.Renderer`` patched to raise what PyOpenGL raises
(in-process), or the library's ``dlopen`` made to fail in a subprocess (end to end).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import mujoco
import pytest
from OpenGL.error import NullFunctionError

from dlam.envs import RenderingSetupError
from dlam.envs._rendering import MujocoCameraRenderer, rendering_setup_errors

XML = "<mujoco><worldbody><camera name='cam' pos='0 0 1'/></worldbody></mujoco>"
OSMESA_ERROR = (
    "Attempt to call an undefined function OSMesaCreateContextExt: the library it belongs to "
    "was not found on this machine. Check bool(OSMesaCreateContextExt) before calling."
)


def _failing_renderer(error: BaseException):
    def renderer(*args, **kwargs):
        raise error

    return renderer


def _build() -> MujocoCameraRenderer:
    model = mujoco.MjModel.from_xml_string(XML)
    return MujocoCameraRenderer(model, mujoco.MjData(model), ["cam"], height=8)


@pytest.mark.parametrize("uid", [0, 1000])
def test_missing_osmesa_names_the_package_and_the_fix(monkeypatch, uid: int) -> None:
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(os, "geteuid", lambda: uid)
    original = NullFunctionError(OSMESA_ERROR)
    monkeypatch.setattr(mujoco, "Renderer", _failing_renderer(original))
    with pytest.raises(RenderingSetupError) as info:
        _build()
    message = str(info.value)
    assert isinstance(info.value, RuntimeError)
    assert info.value.__cause__ is original
    assert "libosmesa6" in message
    command = "apt-get install -y libosmesa6"
    assert (f"`{command}`" if uid == 0 else f"`sudo {command}`") in message
    assert "MUJOCO_GL=osmesa" in message
    assert "OSMesaCreateContextExt" in message  # the original error is quoted


@pytest.mark.parametrize(
    "original",
    [
        ImportError(
            "Cannot initialize a EGL device display. This likely means that your EGL driver "
            "does not support the PLATFORM_DEVICE extension"
        ),
        RuntimeError("Cannot create an EGL context."),
    ],
    ids=["no-device", "no-context"],
)
def test_failing_egl_suggests_osmesa(monkeypatch, original: BaseException) -> None:
    monkeypatch.setenv("MUJOCO_GL", "egl")
    monkeypatch.setattr(mujoco, "Renderer", _failing_renderer(original))
    with pytest.raises(RenderingSetupError) as info:
        _build()
    message = str(info.value)
    assert info.value.__cause__ is original
    assert "MUJOCO_GL=egl" in message
    assert "MUJOCO_GL=osmesa PYOPENGL_PLATFORM=osmesa" in message
    assert "apt-get install -y libosmesa6" in message


@pytest.mark.parametrize(
    "original", [ValueError("bad size"), RuntimeError("unrelated"), KeyError("cam")]
)
def test_other_errors_pass_through(monkeypatch, original: BaseException) -> None:
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    with pytest.raises(type(original)) as info, rendering_setup_errors():
        raise original
    assert info.value is original
    assert not isinstance(info.value, RenderingSetupError)


def test_no_double_wrapping() -> None:
    inner = RenderingSetupError("MUJOCO_GL=osmesa: already explained")
    with pytest.raises(RenderingSetupError) as info, rendering_setup_errors():
        raise inner
    assert info.value is inner


# End to end: the library itself cannot be loaded (dlopen of a name containing HIDE fails),
# then dlam.envs is imported and a MetaWorld env renders.
_SCRIPT = textwrap.dedent(
    """
    import ctypes, os
    hidden = os.environ["HIDE"]
    cdll_init = ctypes.CDLL.__init__

    def cdll(self, name, *args, **kwargs):
        if name and hidden in str(name):
            raise OSError(f"{name}: cannot open shared object file: No such file or directory")
        cdll_init(self, name, *args, **kwargs)

    ctypes.CDLL.__init__ = cdll
    try:
        from dlam.envs import make_metaworld_env

        make_metaworld_env("reach", resolution=8).reset()
    except Exception as error:
        print("ERROR", type(error).__name__, "CAUSE", type(error.__cause__).__name__)
        print(error)
    else:
        print("NO ERROR")
    """
)


@pytest.mark.mujoco
@pytest.mark.parametrize(
    ("backend", "hidden", "expected"),
    [
        ("osmesa", "OSMesa", ["`sudo apt-get install -y libosmesa6`", "MUJOCO_GL=osmesa"]),
        ("egl", "EGL", ["MUJOCO_GL=egl", "MUJOCO_GL=osmesa PYOPENGL_PLATFORM=osmesa"]),
    ],
)
def test_missing_library_end_to_end(backend: str, hidden: str, expected: list[str]) -> None:
    env = {
        **os.environ,
        "MUJOCO_GL": backend,
        "PYOPENGL_PLATFORM": backend,
        "HIDE": hidden,
        "OMP_NUM_THREADS": "1",
    }
    # a non-root user, so that the command carries sudo
    script = "import os; os.geteuid = lambda: 1000\n" + _SCRIPT
    result = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "ERROR RenderingSetupError" in result.stdout, result.stdout + result.stderr[-3000:]
    for text in expected:
        assert text in result.stdout, result.stdout
