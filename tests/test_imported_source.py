"""A process digests the code it imported, not its files as they are later: a module
edited while a process runs is neither digested nor imported again in it."""

import json

from tests.helpers.package_copy import copy_project, run_python

EDITS = r"""
import importlib, json, pathlib, sys
import navexp
from navexp.imported_source import source_text
package = pathlib.Path(navexp.__file__).parent

def edit(module, old, new):
    path = package / module
    path.write_text(path.read_text().replace(old, new))

def imported(name):
    try:
        return importlib.import_module(name) is not None
    except ImportError as err:
        return str(err)

from navexp.config import groups
edit("config/groups.py", '("exact", "crowdnav")', '("crowdnav", "exact")')
try:
    importlib.reload(groups)  # as IPython's autoreload does
    reload = "reloaded"
except ImportError as err:
    reload = str(err)
source_text("navexp.analysis.styles")  # digested before it is imported
edit("analysis/styles.py", "\nimport ", "\nEDITED = True\nimport ")
source_text("navexp.analysis.summaries")  # digested, not edited: it imports
print(json.dumps({
    "reload": reload,
    "rules": list(groups.COLLISION_RULES),
    "edited": imported("navexp.analysis.styles"),
    "unedited": imported("navexp.analysis.summaries"),
}))
"""


def test_a_module_edited_after_its_import_or_digest_is_not_imported_again(tmp_path):
    root = copy_project(tmp_path)
    out = json.loads(run_python(root, "-c", EDITS).stdout.strip().splitlines()[-1])
    assert "groups.py changed after this process read it" in out["reload"]
    assert "start a new Python process" in out["reload"]
    assert out["rules"] == ["exact", "crowdnav"]  # the code its digests are of
    assert "styles.py changed after this process read it" in out["edited"]
    assert out["unedited"] is True
