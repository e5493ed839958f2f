"""The networks take tensors only: no module of ``taxpolicy.model`` reaches the data pipeline (raw-cloud
preparation is ``taxpolicy.predictor``'s), directly or through another ``taxpolicy`` module. Read from
the sources with ``ast``, so imports inside functions count too."""

import ast
from pathlib import Path

import taxpolicy

PKG = Path(taxpolicy.__file__).parent


def _source(module: str) -> Path | None:
    top, *parts = module.split(".")
    if top != "taxpolicy":
        return None
    base = PKG.joinpath(*parts)
    for f in (base.with_suffix(".py"), base / "__init__.py"):
        if f.is_file():
            return f
    return None


def _direct_imports(module: str) -> set[str]:
    """The ``taxpolicy`` modules one module imports (a ``from X import name`` of a submodule counts
    as that submodule), with the packages above each (importing them runs their ``__init__``)."""
    path = _source(module)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([node.module] if node.module else []))
            else:
                base = node.module
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names if _source(f"{base}.{a.name}"))
    out = set()
    for name in found:
        if name == "taxpolicy" or name.startswith("taxpolicy."):
            parts = name.split(".")
            out.update(".".join(parts[:i]) for i in range(1, len(parts) + 1) if _source(".".join(parts[:i])))
    return out


def reached(module: str) -> set[str]:
    """Every ``taxpolicy`` module that importing ``module`` imports, transitively (its own packages'
    ``__init__`` included)."""
    parts = module.split(".")
    seen, todo = set(), [".".join(parts[:i]) for i in range(1, len(parts) + 1)]
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo.extend(_direct_imports(m) - seen)
    return seen - {module}


def _model_modules() -> list[str]:
    files = sorted((PKG / "model").glob("*.py"))
    return [f"taxpolicy.model.{f.stem}" if f.stem != "__init__" else "taxpolicy.model" for f in files]


def test_model_modules_import_only_the_config_and_each_other():
    mods = _model_modules()
    assert {"taxpolicy.model", "taxpolicy.model.taxpose", "taxpolicy.model.baseline"} <= set(mods)
    for m in mods:
        outside = {r for r in reached(m) if not r.startswith("taxpolicy.model")}
        assert outside <= {"taxpolicy", "taxpolicy.config"}, (m, outside)
        assert not {"taxpolicy.data", "taxpolicy.clouds"} & reached(m), m


def test_the_import_reader_sees_the_data_pipeline_where_it_is_used():
    # the predictor imports it at the top and the policy reaches it through an import inside a
    # function: the reader must find both, or the test above proves nothing
    assert "taxpolicy.clouds" in _direct_imports("taxpolicy.predictor")
    assert "taxpolicy.predictor" in _direct_imports("taxpolicy.policy")
    assert "taxpolicy.clouds" in reached("taxpolicy.policy")
    assert {"taxpolicy.model", "taxpolicy.model.heads"} <= reached("taxpolicy.predictor")
