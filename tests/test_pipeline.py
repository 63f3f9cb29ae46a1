"""The pipeline as data: documents, profiles, the record every model saves, and `sss extract --pipeline`."""

import json
from dataclasses import fields

import pytest
from conftest import run_sss

from extractors.extract import extract
from extractors.io import read_cloud
from extractors.model import SemanticModel
from extractors.params import PROFILES, STAGES, ExtractParams
from extractors.pipeline import (
    REGISTRY,
    PipelineError,
    load_pipeline,
    pipeline_document,
    pipeline_record,
    profile_pipeline,
)

CUSTOM = ExtractParams().with_overrides({"preprocess.filter_radius": 0.35, "space.cell": 8.0, "area.grid": "2d",
                                         "area.ground_extension": False, "segment.merge_gap": None})


def _without_seconds(d):
    """A model's dict without its timings, the one part that changes from run to run."""
    if isinstance(d, dict):
        return {k: _without_seconds(v) for k, v in d.items() if not (k == "seconds" or k.endswith("_seconds"))}
    if isinstance(d, list):
        return [_without_seconds(v) for v in d]
    return d


def _doc(*entries):
    return {"pipeline": [{"stage": s} if isinstance(s, str) else s for s in entries]}


def test_the_registry_runs_the_parameter_groups_in_order():
    assert list(REGISTRY) == [f.name for f in fields(ExtractParams)] == list(STAGES[:-1])
    for f in fields(ExtractParams):
        assert REGISTRY[f.name].params is type(getattr(ExtractParams(), f.name))


@pytest.mark.parametrize("params", [ExtractParams(), ExtractParams.profile("airborne"), CUSTOM])
def test_pipeline_documents_round_trip(params, tmp_path):
    doc = pipeline_document(params)
    assert [s["stage"] for s in doc["pipeline"]] == list(REGISTRY)
    path = tmp_path / "p.json"
    path.write_text(json.dumps(doc, indent=1))
    assert load_pipeline(path) == load_pipeline(str(path)) == load_pipeline(json.dumps(doc)) == params
    assert load_pipeline(pipeline_record(params)) == params
    # a document leaves out what it does not change: the rest comes from the defaults or from base
    assert load_pipeline(_doc("preprocess", "space", {"stage": "area", "grid": "2d"}, "segment")) == \
        ExtractParams().with_overrides({"area.grid": "2d"})
    air = ExtractParams.profile("airborne")
    assert load_pipeline(_doc("preprocess", "space", "area", {"stage": "segment", "distance": 2}), base=air) == \
        air.with_overrides({"segment.distance": 2.0})


def test_profiles_are_pipelines():
    for name in PROFILES:
        doc = profile_pipeline(name)
        assert load_pipeline(json.loads(json.dumps(doc))) == ExtractParams.profile(name)
    assert profile_pipeline("terrestrial") == _doc(*REGISTRY)
    with pytest.raises(PipelineError, match="unknown profile 'underwater'"):
        profile_pipeline("underwater")


def test_a_model_saves_its_pipeline_and_reruns_the_same_extraction(small_scan, tmp_path):
    params = ExtractParams().with_overrides({"segment.distance": 0.25, "area.grid": "2d"})
    first = extract(small_scan.cloud, params).model
    assert first.pipeline == pipeline_record(params)
    assert first.pipeline[2] == {"stage": "area", **first.params["area"], "major_fraction": None}
    path = tmp_path / "model.json"
    first.to_json(path)
    assert json.loads(path.read_text())["format"] == "sss-semantic-model/5"
    assert load_pipeline(path) == params
    again = extract(small_scan.cloud, path).model     # extract() takes a pipeline source too
    assert _without_seconds(again.to_dict()) == _without_seconds(first.to_dict())


def test_a_version_1_model_still_reads(tmp_path):
    params = ExtractParams.profile("airborne")
    model = SemanticModel(source="scan.las", params=params.to_dict(), pipeline=pipeline_record(params))
    old = {k: v for k, v in model.to_dict().items() if k != "pipeline"}
    old["format"] = "sss-semantic-model/1"
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old))
    back = SemanticModel.from_json(path)
    assert back.pipeline is None and back.params == model.params and back.source == "scan.las"
    # a version 1 model saved every stage's parameters, C resolved on its grid: they run the same way
    assert load_pipeline(path).to_dict() == params.to_dict()
    with pytest.raises(ValueError, match="sss-semantic-model/5"):
        SemanticModel.from_dict({**old, "format": "sss-semantic-model/9"})


@pytest.mark.parametrize("doc, message", [
    (_doc("preprocess", "spaces", "area", "segment"), r"entry 2: unknown stage 'spaces' \(did you mean 'space'\?\); "
                                                      "the stages are preprocess, space, area, segment, damage"),
    (_doc("preprocess", "space", {"stage": "area", "cel": 2}, "segment"),
     r"stage 'area': unknown parameter 'cel' \(did you mean 'cell'\?\); its parameters are grid, ground_distance"),
    (_doc("preprocess", "area", "space", "segment"), "stages out of order: preprocess, area, space, segment; .* "
                                                     "run as preprocess, space, area, segment"),
    (_doc("preprocess", "space", "area", "segment", "space"), "stage 'space' appears 2 times"),
    (_doc("preprocess", "area", "segment"), "missing stage"),
    (_doc("preprocess", "space", {"stage": "area", "cell": "2"}, "segment"), 'stage .area.: cell must be a number, '
                                                                            'got "2"'),
    (_doc("preprocess", "space", {"stage": "area", "ground_extension": 1}, "segment"),
     "ground_extension must be true or false, got 1"),
    (_doc("preprocess", "space", "area", {"stage": "segment", "min_points": 2.5}), "min_points must be an integer"),
    (_doc("preprocess", "space", {"stage": "area", "grid": "4d"}, "segment"), "'area': grid must be '2d' or '3d'"),
    (_doc("preprocess", "space", "area", {"stage": "segment", "distance": None}), "distance must be a number, got nul"),
    (_doc("preprocess", "space", "area", ["segment"]), r'entry 4 must be an object with a "stage" name'),
    ({"stages": []}, "unknown key.*'stages'"),
    ({"pipeline": "preprocess"}, '"pipeline" must be a list of stages'),
    ('{"pipeline": [\n  {"stage": "preprocess",}\n]}', "not valid JSON: line 2, column 26: Expecting property name"),
])
def test_bad_pipelines_name_the_problem(doc, message):
    with pytest.raises(PipelineError, match=message):
        load_pipeline(doc)


@pytest.mark.e2e
def test_bad_pipeline_files_name_the_file(tmp_path):
    with pytest.raises(PipelineError, match="nope.json: no such pipeline file"):
        load_pipeline(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_doc({"stage": "preprocess", "radius": 0.3}, "space", "area", "segment")))
    with pytest.raises(PipelineError, match=r"bad.json: stage 'preprocess': unknown parameter 'radius'"):
        load_pipeline(bad)
    # the command line refuses it before it reads the cloud
    r = run_sss("extract", tmp_path / "missing.las", "--pipeline", bad)
    assert r.returncode == 1 and "bad.json: stage 'preprocess': unknown parameter 'radius'" in r.stderr
    assert "missing.las" not in r.stderr


def _extract(scan, out, *args, in_process=False):
    r = run_sss("extract", scan, "--out", out, "--quiet", *args, check=True, in_process=in_process)
    return r.stdout, json.loads(out.read_text())


@pytest.mark.e2e
@pytest.mark.slow
def test_cli_pipeline_gives_the_model_of_the_same_flags(tmp_path):
    scan = tmp_path / "scan.laz"
    run_sss("scene", "synth", "--out", scan, "--points", 60000, "--seed", 3, "--scanners", 2, check=True)
    labels = tmp_path / "labels.las"
    by_flags, flags_model = _extract(scan, tmp_path / "flags.json", "--grid", "2d", "--segment-distance", 0.25,
                                     "--labels-out", labels)
    pipeline = tmp_path / "p.json"
    pipeline.write_text(json.dumps(_doc("preprocess", "space", {"stage": "area", "grid": "2d"},
                                        {"stage": "segment", "distance": 0.25})))
    by_file, file_model = _extract(scan, tmp_path / "file.json", "--pipeline", pipeline, in_process=True)
    assert _without_seconds(file_model) == _without_seconds(flags_model)
    params_line = [line for line in by_flags.splitlines() if line.startswith("parameters:")]
    assert params_line and params_line == [line for line in by_file.splitlines() if line.startswith("parameters:")]
    assert read_cloud(labels).processing["pipeline"] == flags_model["pipeline"]
    # the saved model is a pipeline too; the profile applies on top of it, and the flags on top of both
    _, model = _extract(scan, tmp_path / "again.json", "--pipeline", tmp_path / "flags.json", "--profile", "airborne",
                        "--segment-distance", 0.3, in_process=True)
    area = {s["stage"]: s for s in model["pipeline"]}["area"]
    assert area["grid"] == "2d" and area["ground_method"] == "surface"
    assert model["params"]["preprocess"]["filter_radius"] == PROFILES["airborne"]["preprocess.filter_radius"]
    assert model["params"]["segment"]["distance"] == 0.3
