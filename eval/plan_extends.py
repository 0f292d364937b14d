"""A report plan that extends another: `extends = "experiments/domain_gap.toml"` makes a study of its own (its title
and report sections) over the base plan's definitions, so that it trains nothing the base has trained already and
copies none of its tables.

What the extending plan takes from its base: `runs`, `data_dir`, `seeds`, every [budget.*], [datasets.*],
[sequences.*] and [experiments.*] table (its own tables of those kinds are added, and replace the base's of the
same name; a budget table of its own is laid over the base's key by key). What it does not take: the base's title
and report sections ([matrix], [camera], [signals], ...), which describe the base's own report, and the base
budgets' `experiments = [...]` lists, which chose that report's models: an extending plan trains the experiments its
own sections name (with what they are fine-tuned from or taught by), unless one of its own budget tables lists
them. Paths in the `extends` value are relative to the current folder, as every path of a plan. One level only: the
base may not extend a third plan.
"""

from __future__ import annotations

from pathlib import Path

from eval.report.signals_section import signal_experiments
from scenegen.config import load_toml
from scenegen.errors import UserError

INHERITED_TABLES = ("datasets", "sequences", "experiments")
INHERITED_KEYS = ("runs", "data_dir", "seeds", "seed")


def read_plan_toml(path: Path) -> dict:
    """The plan file's tables, with its base's definitions merged in when it extends one (see the module docstring)."""
    raw = load_toml(path)
    if "extends" not in raw:
        return raw
    base_path = Path(str(raw["extends"]))
    if not base_path.is_file():
        raise UserError(f"plan {path}: extends = {str(base_path)!r}, which is not a file (paths in a plan are relative "
                        f"to the current folder)")
    base = load_toml(base_path)
    if "extends" in base:
        raise UserError(f"plan {path} extends {base_path}, which extends another plan; extend that one directly")
    merged = {key: base[key] for key in INHERITED_KEYS if key in base}
    for key in INHERITED_TABLES:
        merged[key] = {**base.get(key, {}), **raw.get(key, {})}
    budgets = {name: {k: v for k, v in table.items() if k != "experiments"}
               for name, table in base.get("budget", {}).items()}
    for name, table in raw.get("budget", {}).items():
        budgets[name] = {**budgets.get(name, {}), **table}
    merged["budget"] = budgets
    merged.update({key: value for key, value in raw.items() if key not in (*INHERITED_TABLES, "budget")})
    merged["extends"] = str(base_path)
    return merged


def named_experiments(raw: dict) -> list[str]:
    """The experiments a plan's report sections name, in order: what an extending plan trains."""
    matrix = raw.get("matrix", {})
    names = [matrix.get(k) for k in ("sim_only", "real_only", "finetuned")] + list(matrix.get("mixes", []))
    names += list(raw.get("features", {}).get("models", [])) + list(raw.get("camera", {}).get("models", []))
    names += [raw.get("generalisation", {}).get("model"), raw.get("sgbm", {}).get("compare"),
              raw.get("qualitative", {}).get("model")]
    names += signal_experiments(raw.get("signals", {}))
    return list(dict.fromkeys(n for n in names if n))


def with_dependencies(names: list[str], experiments: dict) -> list[str]:
    """names and, transitively, the experiments they are fine-tuned from or taught by (those first)."""
    out: list[str] = []

    def visit(name: str) -> None:
        if name in out or name not in experiments:
            return
        for dep in experiments[name].depends_on():
            visit(dep)
        out.append(name)

    for name in names:
        visit(name)
    return out
