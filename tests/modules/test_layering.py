"""dlam.modules is the bottom layer: it imports nothing from the losses, evaluation, training or
recipes, and the flow actor's former module path still names the package's objects."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import dlam.modules

MODULES_DIR = Path(dlam.modules.__file__).parent
UPPER_LAYERS = ("dlam.objectives", "dlam.eval", "dlam.training", "dlam.recipes")


def _imported_modules(path: Path) -> list[str]:
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.append(node.module)
    return names


@pytest.mark.parametrize(
    "path", sorted(MODULES_DIR.rglob("*.py")), ids=lambda p: str(p.relative_to(MODULES_DIR))
)
def test_modules_import_no_upper_layer(path: Path) -> None:
    upper = [
        name
        for name in _imported_modules(path)
        if any(name == layer or name.startswith(layer + ".") for layer in UPPER_LAYERS)
    ]
    assert not upper, f"{path} imports {upper}"


def test_former_flow_actor_path() -> None:
    import dlam.modules.flow as flow
    import dlam.modules.flow_actor as former
    import dlam.objectives.flow_matching as flow_matching
    from dlam.keys import generated_latent_key

    for name in former.__all__:
        assert getattr(former, name) is getattr(flow, name)
        assert getattr(dlam.modules, name, getattr(flow, name)) is getattr(flow, name)
    assert former.generated_latent_key is generated_latent_key
    for name in ("euler_integrate", "flow_interpolate", "flow_target_velocity", "sample_flow_time"):
        assert getattr(flow_matching, name) is getattr(flow, name)
