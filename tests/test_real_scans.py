"""The area classes on labelled real scans that nobody here made, with the defaults `sss extract` uses.

The profile is chosen from each cloud (``--profile auto``), as a user who gives no option gets it.
Thresholds sit a little under what the pipeline reaches; ``bench/real_scans.py`` prints the figures
for every labelled scan, and ``docs/benchmarks.md`` holds them.
"""

import pytest
from conftest import SHARED_DATA, needs_data

from extractors.evaluation.real_scans import SCANS, read_scan, score_scan
from extractors.extract import extract, params_for

# scan -> (overall, {class: recall}) floors; the pipeline reaches, in the same order:
# sample_c 0.990 (ground 1.000, building 0.999), IGN LiDAR HD 0.920 (1.000, 0.924, vegetation 0.839),
# Saint-Barthelemy 0.860 (0.994, 0.813, 0.827), AHN3 0.945 (0.999, 0.802)
FLOORS = {
    "sample_c.las": (0.97, {"ground": 0.98, "building": 0.98}),
    "ign_lidarhd_77055_627760.laz": (0.89, {"ground": 0.98, "building": 0.88, "vegetation": 0.80}),
    "ign_st_barth_100m.laz": (0.83, {"ground": 0.97, "building": 0.78, "vegetation": 0.77}),
    "ahn3_delft_cropped.laz": (0.91, {"ground": 0.96, "building": 0.77}),
}


@pytest.mark.slow
@needs_data
@pytest.mark.parametrize("name", sorted(FLOORS))
def test_labelled_real_scan_accuracy(name):
    scan = SCANS[name]
    cloud = read_scan(scan, SHARED_DATA)
    params, choice = params_for(cloud)
    assert choice["profile"] == "airborne"
    ex = extract(cloud, params, profile=choice)
    s = score_scan(scan, cloud, ex.keep, ex.codes)
    overall, recalls = FLOORS[name]
    assert s["overall_accuracy"] >= overall, s
    for cls, floor in recalls.items():
        assert s[cls]["recall"] >= floor, (cls, s[cls])
    assert ex.model.stats["profile"]["overrides"]["area.cell"] == params.area.cell


@pytest.mark.slow
@needs_data
def test_the_sparse_isprs_sample_keeps_its_points_and_its_ground():
    # points 2 m apart: the airborne profile's fixed 3 m radius filter drops 1,918 of its 8,608
    # points; auto's radii follow the spacing
    scan = SCANS["isprs_samp54.txt"]
    cloud = read_scan(scan, SHARED_DATA)
    params, choice = params_for(cloud)
    ex = extract(cloud, params)
    s = score_scan(scan, cloud, ex.keep, ex.codes)
    assert s["dropped"] < 50
    assert s["ground_error"]["total"] < 0.055      # 4.84 %; SMRF 7.93 % at its defaults, 6.10 % tuned on 11
