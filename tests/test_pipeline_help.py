"""The analysis pipelines' ``--help`` and their unknown keys (plot, compare, replay,
envelope, benchmark): each key of the pipeline's config file with its default and meaning,
and a misspelled key answered with the closest ones, in one line."""

import ast
import re

import pytest
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from navexp.cli.error_lines import error_line
from navexp.cli.help_page import CONFIG_DIR
from navexp.cli.hydra_store import CONFIG_ERRORS
from navexp.cli.pipeline_page import Pipeline, pipeline_help_page, pipeline_keys
from navexp.cli.schemas import ReplaySchema
from tests.helpers.pipelines import ROOT, run_cli

SCHEMAS = {"replay": ReplaySchema}
PIPELINES = ("plot", "compare", "replay", "envelope", "benchmark")


def pipeline(name: str) -> Pipeline:
    """The pipeline ``pipelines/<name>.py`` as it calls ``run_cli`` (its own docstring)."""
    doc = ast.get_docstring(ast.parse((ROOT / "pipelines" / f"{name}.py").read_text()))
    return Pipeline(doc, name, SCHEMAS.get(name))


def leaves(node, prefix=""):
    """``(dotted key, value)`` of every value a loaded config file gives."""
    for key, value in node.items():
        if isinstance(value, dict):
            yield from leaves(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


@pytest.mark.parametrize("name", PIPELINES)
def test_a_pipeline_help_gives_every_key_of_its_config_its_default_and_meaning(name):
    page = pipeline_help_page(pipeline(name))
    loaded = OmegaConf.to_container(OmegaConf.load(CONFIG_DIR / f"{name}.yaml"), resolve=False)
    given = [(k, v) for k, v in leaves(loaded) if k.split(".")[0] not in ("hydra", "defaults")]
    assert len(given) >= 3
    for key, value in given:  # the file as OmegaConf reads it, not as the page's parser does
        line = re.search(rf"^  {re.escape(key)} = (.+?)  +(\S.*)$", page, re.M)
        assert line, f"{name}.yaml: {key} has no line with a meaning"
        assert yaml.safe_load(line.group(1)) == value, key
    for field in ("episode", "fps") if name == "replay" else ():
        assert re.search(rf"^  {field} = \S+ +\S", page, re.M), field
    assert page.startswith(f"navexp {name}: ") and "schema" not in page


def test_a_pipeline_help_is_its_page_and_exits_0():
    proc = run_cli("plot.py", "--help")
    assert proc.stdout == pipeline_help_page(pipeline("plot"))
    assert "x = null" in proc.stdout and "Hydra's own flags" in proc.stdout


def test_a_misspelled_pipeline_key_is_one_line_with_the_closest_ones():
    proc = run_cli("plot.py", "studdy=x", check=False)
    assert proc.returncode == 2
    assert proc.stderr == "navexp: error: studdy: unknown key: did you mean study or study_dir?\n"


@pytest.mark.parametrize("name, override, line", [
    ("benchmark", "end_to_end.controler=vo",
     "end_to_end.controler: unknown key: did you mean end_to_end.controller?"),
    ("benchmark", "crowd_agent=[5]", "crowd_agent: unknown key: did you mean crowd_agents or crowd_only?"),
    ("envelope", "escape_serch=3", "escape_serch: unknown key: did you mean escape_search or escape_seed?"),
    ("replay", "episod=3", "episod: unknown key: did you mean episode?"),
])  # fmt: skip
def test_an_unknown_key_of_each_config_kind_gets_the_closest_ones(name, override, line):
    # an untyped config file (Hydra: "not in struct") and replay's typed one
    with pytest.raises(CONFIG_ERRORS) as err:
        with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
            compose(name, overrides=[override])
    assert error_line(err.value, [k.name for k in pipeline_keys(pipeline(name))]) == line
