"""Point-cloud readers and writers, on the real scans in ../shared/data and on broken copies of them."""

import numpy as np
import pytest
from conftest import SHARED_DATA, needs_data

from extractors.io import read_cloud, write_e57, write_las, write_ply
from extractors.pointcloud import PointCloud, PointCloudError


@needs_data
def test_las_sample_c_with_classes():
    c = read_cloud(SHARED_DATA / "sample_c.las")
    assert len(c) == 14408
    counts = dict(zip(*np.unique(c.classification, return_counts=True), strict=True))
    assert counts[2] == 1368 and counts[6] == 12525
    lo, hi = c.bounds()
    assert np.allclose(hi - lo, [83.4, 74.88, 28.7], atol=0.1)
    assert abs(c.world[:, 0].min() - 674521.92) < 0.01       # UTM-sized, still exact to the centimetre
    assert c.rgb is not None and c.intensity is not None


@needs_data
def test_laz_in_feet_is_converted_to_metres():
    c = read_cloud(SHARED_DATA / "autzen_trim.laz")
    assert len(c) == 110000 and c.unit_factor == pytest.approx(0.3048)
    lo, hi = c.bounds()
    assert np.allclose(hi - lo, np.array([1177.46, 562.70, 114.25]) * 0.3048, atol=0.05)
    assert c.crs_wkt and "Lambert" in c.crs_wkt
    assert dict(zip(*np.unique(c.classification, return_counts=True), strict=True)) == {1: 83893, 2: 26107}
    forced = read_cloud(SHARED_DATA / "autzen_trim.laz", units="m")
    assert np.allclose(forced.bounds()[1] - forced.bounds()[0], np.array([1177.46, 562.70, 114.25]), atol=0.05)


@needs_data
def test_copc_laz_14():
    c = read_cloud(SHARED_DATA / "lone-star.copc.laz")
    assert len(c) == 518862 and c.unit_factor == 1.0
    lo, hi = c.bounds()
    assert np.allclose(hi - lo, [32.4, 40.8, 15.7], atol=0.1)


@needs_data
def test_pcd_binary_compressed_float32_utm():
    c = read_cloud(SHARED_DATA / "isprs_samp11.pcd")
    g = read_cloud(SHARED_DATA / "isprs_samp11_ground.pcd")
    assert len(c) == 38010 and len(g) == 21786
    assert c.offset[1] > 5.4e6 and np.abs(c.xyz).max() < 1000     # metric work happens on small numbers
    # every reference ground point is a point of the sample
    world = {tuple(p) for p in np.round(c.world, 2)}
    assert all(tuple(p) in world for p in np.round(g.world[:500], 2))


def _copy(tmp_path, name, data: bytes):
    p = tmp_path / name
    p.write_bytes(data)
    return p


@needs_data
@pytest.mark.parametrize("name", ["sample_c.las", "autzen_trim.laz", "isprs_samp11.pcd"])
def test_truncated_copies_are_refused(tmp_path, name):
    data = (SHARED_DATA / name).read_bytes()
    broken = _copy(tmp_path, name, data[: len(data) // 2])
    with pytest.raises(PointCloudError) as err:
        read_cloud(broken)
    assert name in str(err.value)


@needs_data
@pytest.mark.parametrize("name", ["sample_c.las", "isprs_samp11.pcd"])
def test_corrupt_headers_are_refused(tmp_path, name):
    data = bytearray((SHARED_DATA / name).read_bytes())
    data[0:16] = b"\x00garbage-bytes!\x00"
    with pytest.raises(PointCloudError, match=name):
        read_cloud(_copy(tmp_path, name, bytes(data)))


def test_nan_and_infinite_coordinates_are_refused(tmp_path):
    p = tmp_path / "bad.xyz"
    p.write_text("0 0 0\n1 1 1\nnan 2 2\n3 inf 3\n")
    with pytest.raises(PointCloudError, match=r"2 point\(s\) have NaN or infinite coordinates \(first: point 2"):
        read_cloud(p)


def test_empty_clouds_are_refused(tmp_path):
    p = tmp_path / "empty.xyz"
    p.write_text("# no points here\n")
    with pytest.raises(PointCloudError, match="empty"):
        read_cloud(p)
    (tmp_path / "zero.las").write_bytes(b"")
    with pytest.raises(PointCloudError, match="empty"):
        read_cloud(tmp_path / "zero.las")
    empty = PointCloud(np.zeros((0, 3)))
    write_ply(empty, tmp_path / "empty.ply")
    with pytest.raises(PointCloudError, match="empty"):
        read_cloud(tmp_path / "empty.ply")


def test_unknown_format_and_unit(tmp_path):
    p = tmp_path / "scan.foo"
    p.write_text("1 2 3\n")
    with pytest.raises(PointCloudError, match="unknown point cloud format"):
        read_cloud(p)
    q = tmp_path / "scan.xyz"
    q.write_text("1 2 3\n4 5 6\n")
    with pytest.raises(PointCloudError, match="unknown unit"):
        read_cloud(q, units="furlong")
    feet = read_cloud(q, units="ft")
    assert np.allclose(feet.world, np.array([[1, 2, 3], [4, 5, 6]]) * 0.3048)


def test_text_formats(tmp_path):
    xyz = tmp_path / "a.xyz"
    xyz.write_text("10.5,20.25,3.0,100,200,30\n11.5,21.25,4.0,110,210,40\n")
    c = read_cloud(xyz)
    assert np.allclose(c.world, [[10.5, 20.25, 3.0], [11.5, 21.25, 4.0]]) and c.rgb.tolist()[1] == [110, 210, 40]
    pts = tmp_path / "a.pts"
    pts.write_text("2\n1 2 3 -100 10 20 30\n4 5 6 50 40 50 60\n")
    c = read_cloud(pts)
    assert c.intensity.tolist() == [1948, 2098] and c.rgb.tolist()[0] == [10, 20, 30]
    short = tmp_path / "b.pts"
    short.write_text("3\n1 2 3 -100 10 20 30\n4 5 6 50 40 50 60\n")
    with pytest.raises(PointCloudError, match="truncated"):
        read_cloud(short)
    ragged = tmp_path / "c.xyz"
    ragged.write_text("1 2 3\n4 5\n")
    with pytest.raises(PointCloudError, match="line 2 has 2 columns"):
        read_cloud(ragged)


def _cloud(n=2000, seed=0):
    rng = np.random.default_rng(seed)
    return PointCloud(rng.uniform(0, 50, (n, 3)), offset=np.array([512000.0, 5403000.0, 250.0]),
                      intensity=rng.integers(0, 65535, n).astype(np.uint16),
                      classification=rng.choice([1, 2, 5, 6], n).astype(np.uint8),
                      instance=rng.integers(0, 40, n).astype(np.uint32),
                      scanner_index=rng.integers(0, 2, n).astype(np.uint16),
                      scanner_origins=np.array([[10.0, 10.0, 1.5], [40.0, 30.0, 1.6]]),
                      normals=rng.normal(size=(n, 3)).astype(np.float32))


@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_las_round_trip_keeps_labels_normals_instances_and_scanners(tmp_path, suffix):
    c = _cloud()
    path = write_las(c, tmp_path / f"c{suffix}", processing={"stage": "test", "params": {"a": 1}})
    r = read_cloud(path)
    assert np.abs(r.world - c.world).max() <= 0.0006            # 1 mm quantisation
    assert np.array_equal(r.classification, c.classification) and np.array_equal(r.instance, c.instance)
    assert np.array_equal(r.scanner_index, c.scanner_index)
    assert np.allclose(r.scanner_origins + r.offset, c.scanner_origins + c.offset)
    assert np.allclose(r.normals, c.normals) and np.array_equal(r.intensity, c.intensity)
    assert r.processing == {"stage": "test", "params": {"a": 1}}


def test_ply_round_trip(tmp_path):
    c = _cloud()
    r = read_cloud(write_ply(c, tmp_path / "c.ply"))
    assert np.allclose(r.world, c.world) and np.array_equal(r.classification, c.classification)
    assert np.allclose(r.normals, c.normals) and np.array_equal(r.instance, c.instance)


def test_e57_round_trip_keeps_scanner_poses(tmp_path):
    c = _cloud()
    r = read_cloud(write_e57(c, tmp_path / "c.e57"))
    assert len(r) == len(c)
    order_c = np.lexsort(np.round(c.world, 4).T)
    order_r = np.lexsort(np.round(r.world, 4).T)
    assert np.allclose(r.world[order_r], c.world[order_c], atol=1e-6)
    assert np.allclose(r.scanner_origins + r.offset, c.scanner_origins + c.offset)


@needs_data
def test_a_real_scan_with_nan_coordinates_is_refused(tmp_path):
    c = read_cloud(SHARED_DATA / "sample_c.las")
    c.xyz[[10, 20]] = [np.nan, 0.0, np.inf]
    path = write_ply(c, tmp_path / "sample_c_nan.ply")
    with pytest.raises(PointCloudError, match=r"sample_c_nan.ply: 2 point\(s\) have NaN or infinite coordinates "
                                              r"\(first: point 10"):
        read_cloud(path)


# --- headers that put the whole coordinate in the integers (issue: IGN LiDAR HD) ---

def _write_raw_las(path, world, *, offsets, scales, point_format=6, **fields):
    import laspy

    header = laspy.LasHeader(point_format=point_format, version="1.4")
    header.offsets = offsets
    header.scales = scales
    las = laspy.LasData(header)
    las.x, las.y, las.z = world[:, 0], world[:, 1], world[:, 2]
    for k, v in fields.items():
        setattr(las, k, v)
    las.write(str(path))
    return path


def test_a_header_with_zero_offsets_reads_small_local_coordinates_and_writes_back(tmp_path):
    rng = np.random.default_rng(3)
    world = np.round(np.c_[rng.uniform(770550, 770600, 500), rng.uniform(6277550, 6277600, 500),
                           rng.uniform(60, 79, 500)], 2)
    path = _write_raw_las(tmp_path / "zero.las", world, offsets=[0.0, 0.0, 0.0], scales=[0.01, 0.01, 0.01])
    c = read_cloud(path)
    assert c.offset.tolist() == np.floor(world.min(axis=0)).tolist()      # not the header's zeros
    assert np.abs(c.xyz).max() < 60 and np.abs(c.world - world).max() < 1e-6
    out = write_las(c, tmp_path / "labels.las", classification=np.full(500, 2))
    back = read_cloud(out)
    assert np.abs(back.world - world).max() <= 0.0005 + 1e-9       # 1 mm integers
    # a cloud whose own offset is 0, as a caller may build it, writes as well
    raw = PointCloud(world.copy())
    assert np.abs(read_cloud(write_las(raw, tmp_path / "raw.las")).world - world).max() <= 0.0005 + 1e-9


@needs_data
def test_ign_lidar_hd_tile_reads_near_its_offset_with_returns_and_near_infrared(tmp_path):
    c = read_cloud(SHARED_DATA / "ign_lidarhd_77055_627760.laz")
    assert len(c) == 60653 and c.offset[1] > 6.2e6 and np.abs(c.xyz).max() < 60
    assert c.nir is not None and c.rgb is not None
    assert c.number_of_returns.max() == 5 and (c.return_number <= c.number_of_returns).all()
    later = c.later_returns()
    assert 0.1 < later.mean() < 0.3     # light through the crowns
    back = read_cloud(write_las(c, tmp_path / "copy.laz"))
    assert (back.return_number == c.return_number).all() and (back.nir == c.nir).all()
    assert np.abs(back.world - c.world).max() < 1e-6
    # `sss extract FILE --labels-out L.las` on this file: tests/test_scan_kind.py


def test_the_las_frame_keeps_integers_in_range():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from extractors.io.las import frame_for

    @settings(max_examples=200, deadline=None)
    @given(st.lists(st.tuples(st.floats(-1e7, 1e7), st.floats(-1e7, 1e7), st.floats(-1e4, 1e4)),
                    min_size=1, max_size=20))
    def check(points):
        world = np.array(points, dtype=np.float64)
        offset, scale = frame_for(world)
        ints = np.round((world - offset) / scale)
        assert (ints >= 0).all() and (ints < 2 ** 31 - 1).all()
        assert (np.abs(ints * scale + offset - world) <= scale / 2 + 1e-6 * np.abs(world).max()).all()
        span = world.max(axis=0) - world.min(axis=0)
        assert (scale[span < 2e6] == 0.001).all()     # the finest scale wherever it fits

    check()


def test_a_fourth_text_column_of_labels_is_a_label(tmp_path):
    rng = np.random.default_rng(1)
    xyz = rng.uniform(0, 100, (300, 3)) + [512000, 5403000, 300]
    lab = rng.integers(0, 2, 300)
    path = tmp_path / "samp.txt"
    path.write_text("".join(f"{x:.2f}\t{y:.2f}\t{z:.2f}\t{k}\r\n" for (x, y, z), k in zip(xyz, lab, strict=True)))
    c = read_cloud(path)
    assert c.intensity is None and c.extra["label"].tolist() == lab.tolist()
    assert np.abs(c.world - np.round(xyz, 2)).max() < 1e-6
    # a scanner's intensities stay intensities
    inten = rng.integers(0, 4096, 300)
    path.write_text("".join(f"{x:.2f} {y:.2f} {z:.2f} {k}\n" for (x, y, z), k in zip(xyz, inten, strict=True)))
    c = read_cloud(path)
    assert "label" not in c.extra and c.intensity.tolist() == inten.tolist()


@needs_data
def test_isprs_text_sample_reads_its_labels():
    c = read_cloud(SHARED_DATA / "isprs_samp12.txt")
    assert len(c) == 52119 and c.offset[1] > 5.4e6 and np.abs(c.xyz).max() < 1000
    assert set(np.unique(c.extra["label"])) == {0, 1} and c.intensity is None
