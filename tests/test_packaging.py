"""The project's own files: environment.yml agrees with pyproject.toml, the CLI is declared,
the README and CI call the contract commands."""

import re
import tomllib
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def parse(spec: str) -> tuple[str, str]:
    m = re.match(r"^\s*([A-Za-z0-9_.\-]+)\s*(.*)$", spec)
    return m.group(1).lower().replace("_", "-"), m.group(2).replace(" ", "")


def test_environment_yml_matches_pyproject():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    declared = dict(parse(s) for s in project["dependencies"] + project["optional-dependencies"]["test"])
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    conda, pip = [], []
    for item in env["dependencies"]:
        if isinstance(item, dict):
            pip += [s for s in item["pip"] if not s.startswith("-e")]
        else:
            conda.append(item)
    listed = dict(parse(s) for s in conda + pip if parse(s)[0] not in ("python", "pip"))
    assert listed == declared
    # the README's "open either in Jupyter": a front end, and ipympl for the explorer's live plots
    defaults = {parse(s)[0] for s in project["dependencies"]}
    assert {"jupyterlab", "ipympl", "ipykernel", "ipywidgets"} <= defaults


def _makefile_variable(name: str) -> str:
    for line in (ROOT / "Makefile").read_text().splitlines():
        m = re.match(rf"^{name}\s*:?=\s*(.*)$", line)
        if m:
            return m.group(1)
    raise AssertionError(f"the Makefile sets no {name}")


def test_makefile_nbval_env_is_the_notebooks_module_s_made_absolute():
    """make test's NBVAL_ENV is paper_repro.figures.notebooks.NBVAL_ENV with absolute paths: nbval's kernels
    run in notebooks/, where relative ones would name a second workspace (notebooks/build/...)."""
    from paper_repro.figures.notebooks import NBVAL_ENV

    make = dict(item.split("=", 1) for item in _makefile_variable("NBVAL_ENV").split())
    assert make.keys() == NBVAL_ENV.keys()
    for key, value in NBVAL_ENV.items():
        assert make[key] == (value if key == "PAPER_REPRO_SIZE" else f"$(CURDIR)/{value}"), key


def test_make_lab_opens_jupyterlab_on_the_notebooks():
    text = (ROOT / "Makefile").read_text()
    assert re.search(r"^lab: \$\(STAMP\)\s+## ", text, re.M)
    assert re.search(r"^\t\$\(BIN\)/jupyter lab notebooks\b", text, re.M)
    assert "make lab" in (ROOT / "README.md").read_text()


def test_console_script_and_readme_commands():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["scripts"]["paper-repro"] == "paper_repro.cli:main"
    readme = (ROOT / "README.md").read_text()
    assert "make figures" in readme and "make test" in readme
    assert "make test" in (ROOT / ".ci" / "run").read_text()


def test_top_level_layout():
    for name in ("environment.yml", "paper_repro", "notebooks", "figures", "tests", "Makefile", "data_manifest.yaml", "README.md"):
        assert (ROOT / name).exists(), name


def test_compilation_cache_follows_the_environment(tmp_path):
    """Importing paper_repro puts JAX's persistent compilation cache where PAPER_REPRO_JAX_CACHE
    says (by default under ~/.cache), turns it off for 0, and leaves a cache that JAX was given
    itself alone."""
    import os
    import subprocess
    import sys

    code = "import paper_repro, jax; print(jax.config.jax_compilation_cache_dir)"

    def cache_dir(**env):
        base = {k: v for k, v in os.environ.items() if k not in ("PAPER_REPRO_JAX_CACHE", "JAX_COMPILATION_CACHE_DIR")}
        out = subprocess.run([sys.executable, "-c", code], env={**base, **env}, capture_output=True, text=True, check=True)
        return out.stdout.strip()

    assert cache_dir(PAPER_REPRO_JAX_CACHE=str(tmp_path / "c")) == str(tmp_path / "c")
    assert cache_dir(PAPER_REPRO_JAX_CACHE="0") == "None"
    assert cache_dir(XDG_CACHE_HOME=str(tmp_path)) == str(tmp_path / "paper-repro" / "jax")
    assert cache_dir(JAX_COMPILATION_CACHE_DIR=str(tmp_path / "mine")) == str(tmp_path / "mine")
