"""The README's walk from a scan to a SPARQL answer runs as written and gives the answer it states."""

import json
import os
import re
import subprocess

import pytest
from conftest import BIN, ROOT

README = (ROOT / "README.md").read_text()


def walk_section() -> str:
    start = README.index("## From a scan to a SPARQL answer")
    return README[start:README.index("\n## ", start + 1)]


@pytest.mark.e2e
@pytest.mark.slow
def test_the_walk_runs_and_answers_as_the_readme_says(tmp_path):
    section = walk_section()
    script = re.search(r"```sh\n(.*?)```", section, re.S).group(1)
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}", "SSS_DATA": str(tmp_path / "kb")}
    proc = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    answer = proc.stdout[proc.stdout.rindex("region"):]
    rows = dict(re.findall(r"^(data:\S+)\s+sss:(\w+)\s*$", answer, re.M))
    answer_at = section.index("```\n\n") + 5
    prose = section[answer_at:section.index("\n\n", answer_at)]   # the paragraph after the commands
    stated = re.findall(r"`(data:cell-[\w-]+)`", prose)
    assert stated, "the README names no space cells"
    cells = {k: r for k, r in rows.items() if k.startswith("data:cell-")}
    assert set(cells) == set(stated) and set(cells.values()) == {"PO"}, answer
    # the objects by their class: their numbers follow the segmentation's order, which rounding can shift
    objects = {k: r for k, r in rows.items() if not k.startswith("data:cell-")}
    assert sorted(objects.values()) == ["NTPP", "PO"], answer
    area_class = {f"data:object-{o['id']}": o["area_class"]
                  for o in json.loads((tmp_path / "model.json").read_text())["objects"]}
    assert {r: area_class[k] for k, r in objects.items()} == {"PO": "building", "NTPP": "ground"}, answer
    assert "corner of a building (PO)" in prose and "ground's bounding box (NTPP)" in prose
