"""The package's API: shapes and dtypes, the node's values checked against an f64 evaluation
written here, and every kind of bad input raising a Python exception that names it."""

import math

import numpy as np
import pytest

import kpe_node


def test_pinhole_angles_and_sinusoids_match_an_f64_evaluation(pinhole):
    boxes = np.array([[100.0, 50.0, 300.0, 200.0], [10.0, 400.0, 30.0, 470.0]])
    enc = kpe_node.Encoder({"num_frequencies": 3, "lens": "pinhole"})
    out = enc.encode(pinhole, boxes)
    assert out["sparse"].shape == (2, 60) and out["sparse"].dtype == np.float32
    assert out["angles"].shape == (2, 10) and out["angles"].dtype == np.float32
    fx, fy, cx, cy = 500.0, 480.0, 320.0, 240.0
    for (x0, y0, x1, y1), angles, sparse in zip(boxes, out["angles"], out["sparse"]):
        pts = [((x0 + x1) / 2, (y0 + y1) / 2), (x0, y0), (x0, y1), (x1, y0), (x1, y1)]
        want_angles = []
        for u, v in pts:
            want_angles += [math.atan((u - cx) / fx), math.atan((v - cy) / fy)]
        np.testing.assert_allclose(angles, want_angles, atol=3e-7)
        # SPEC section 3: sinusoids(centre angles) ++ sinusoids(corner angles), where
        # sinusoids(a) is, for k, for j, (sin 2^k a_j, cos 2^k a_j).
        def sinusoids(a):
            return [f(2**k * t) for k in range(3) for t in a for f in (math.sin, math.cos)]

        want = sinusoids(want_angles[:2]) + sinusoids(want_angles[2:])
        np.testing.assert_allclose(sparse, want, atol=2e-7)


def test_dense_layouts_and_crops_have_the_documented_shapes(kitti):
    boxes = np.array([[100.0, 50.0, 300.0, 200.0]])
    chw = kpe_node.Encoder({"mode": "dense", "dense.height": 5, "dense.width": 7}).encode(kitti, boxes)
    hwc = kpe_node.Encoder({"mode": "dense", "dense.height": 5, "dense.width": 7, "dense.layout": "hwc"}).encode(kitti, boxes)
    assert chw["dense"].shape == (1, 16, 5, 7) and hwc["dense"].shape == (1, 5, 7, 16)
    assert np.array_equal(chw["dense"].transpose(0, 2, 3, 1), hwc["dense"])
    assert chw["points_beyond_fold"] == 0
    image = np.random.default_rng(3).integers(0, 256, (375, 1242, 3), dtype=np.uint8)
    crops = kpe_node.Encoder({"crops.enabled": True, "crops.height": 32, "crops.width": 24}).crops(kitti, image, boxes)
    assert crops["crops"].shape == (1, 32, 24, 3) and crops["crops"].dtype == np.uint8
    tensors = kpe_node.Encoder({"crops.enabled": True, "crops.height": 8, "crops.width": 8, "crops.format": "tensor"}).crops(kitti, image, boxes)
    assert tensors["tensors"].shape == (1, 3, 8, 8) and tensors["tensors"].dtype == np.float32
    mono16 = np.arange(375 * 1242, dtype=np.uint16).reshape(375, 1242)
    out = kpe_node.Encoder({"crops.enabled": True, "crops.height": 4, "crops.width": 4}).crops(kitti, mono16, boxes)
    assert out["crops"].shape == (1, 4, 4, 1) and out["crops"].dtype == np.uint16


def test_the_arrays_are_numpys_own_and_writable(pinhole):
    out = kpe_node.Encoder().encode(pinhole, np.array([[1.0, 2.0, 30.0, 40.0]]))
    assert out["sparse"].flags["C_CONTIGUOUS"] and out["sparse"].flags["WRITEABLE"]


def test_cxcywh_is_the_node_s_own_box(pinhole):
    enc = kpe_node.Encoder()
    a = enc.encode(pinhole, np.array([[100.0, 50.0, 300.0, 200.0]]))
    b = enc.encode(pinhole, np.array([[200.0, 125.0, 200.0, 150.0]]), box_format="cxcywh")
    assert np.array_equal(a["sparse"], b["sparse"])
    np.testing.assert_array_equal(b["regions"], [[100.0, 50.0, 300.0, 200.0]])


def test_cameras_from_a_dict_and_a_calibration_file(tmp_path, kitti):
    d = {"width": 1242, "height": 375, "distortion_model": "plumb_bob",
         "d": [-0.369, 0.197, 1.35e-3, 5.7e-4, -0.0677],
         "k": [721.5377, 0.0, 609.5593, 0.0, 721.5377, 172.854, 0.0, 0.0, 1.0]}
    cam = kpe_node.Camera.from_camera_info(d)
    boxes = np.array([[10.0, 20.0, 200.0, 300.0]])
    enc = kpe_node.Encoder()
    assert np.array_equal(enc.encode(cam, boxes)["sparse"], enc.encode(kitti, boxes)["sparse"])
    yaml = tmp_path / "kitti.yaml"
    yaml.write_text(
        "image_width: 1242\nimage_height: 375\ncamera_name: kitti\n"
        "camera_matrix: {rows: 3, cols: 3, data: [721.5377, 0.0, 609.5593, 0.0, 721.5377, 172.854, 0.0, 0.0, 1.0]}\n"
        "distortion_model: plumb_bob\n"
        "distortion_coefficients: {rows: 1, cols: 5, data: [-0.369, 0.197, 0.00135, 0.00057, -0.0677]}\n"
    )
    from_file = kpe_node.Camera.from_yaml(str(yaml))
    assert np.array_equal(enc.encode(from_file, boxes)["sparse"], enc.encode(kitti, boxes)["sparse"])


def test_a_parameter_file_as_the_node_reads_it(tmp_path, pinhole):
    f = tmp_path / "p.yaml"
    f.write_text("kpe_encoder:\n  ros__parameters:\n    num_frequencies: 2\n    sparse_points: center\n")
    enc = kpe_node.Encoder(params_file=str(f))
    assert enc.parameter("num_frequencies") == "2"
    assert enc.encode(pinhole, np.array([[1.0, 2.0, 30.0, 40.0]]))["sparse"].shape == (1, 8)


@pytest.mark.parametrize(
    "params, words",
    [
        ({"num_frequencies": 99}, "num_frequencies"),
        ({"mode": "everything"}, "mode"),
        ({"no.such": 1}, "no such parameter"),
        ({"crops.std": [1.0, 0.0, 1.0]}, "crops.std"),
        ({"dense.height": "tall"}, "dense.height"),
        ({"encoding": "camconv"}, "camconv is dense-only"),
    ],
)
def test_bad_parameters_raise_the_node_s_message(params, words):
    with pytest.raises(ValueError, match=words.replace(".", r"\.")):
        kpe_node.Encoder(params)


def test_bad_cameras_raise_the_node_s_message():
    with pytest.raises(ValueError, match="uncalibrated"):
        kpe_node.Camera([0.0] * 9, [], "", 640, 480)
    with pytest.raises(ValueError, match="unknown distortion model"):
        kpe_node.Camera([500.0, 0, 320, 0, 500, 240, 0, 0, 1], [0.1], "spherical", 640, 480)
    with pytest.raises(ValueError, match="K needs 9 numbers"):
        kpe_node.Camera([500.0], [], "", 640, 480)
    with pytest.raises(KeyError, match="width"):
        kpe_node.Camera.from_camera_info({"height": 2, "k": [1.0] * 9})
    with pytest.raises(ValueError, match="image size is zero"):
        kpe_node.Camera([500.0, 0, 320, 0, 500, 240, 0, 0, 1], [], "", 0, 480)


def test_bad_boxes_and_images_raise_naming_the_problem(pinhole):
    enc = kpe_node.Encoder()
    with pytest.raises(ValueError, match="shape"):
        enc.encode(pinhole, np.zeros((2, 3)))
    with pytest.raises(ValueError, match="row 1 is not finite"):
        enc.encode(pinhole, np.array([[1.0, 2, 3, 4], [np.nan, 2, 3, 4]]))
    with pytest.raises(TypeError):
        enc.encode(pinhole, np.zeros((2, 4), dtype=np.float32))
    with pytest.raises(TypeError):
        enc.encode(pinhole, [[1.0, 2.0, 3.0, 4.0]])
    crops = kpe_node.Encoder({"crops.enabled": True})
    boxes = np.array([[1.0, 2.0, 30.0, 40.0]])
    with pytest.raises(ValueError, match="empty"):
        crops.crops(pinhole, np.zeros((0, 640), dtype=np.uint8), boxes)
    with pytest.raises(ValueError, match="dtype"):
        crops.crops(pinhole, np.zeros((480, 640), dtype=np.float32), boxes)
    with pytest.raises(ValueError, match="channels"):
        crops.crops(pinhole, np.zeros((480, 640, 2), dtype=np.uint8), boxes)
    with pytest.raises(ValueError, match="crops.enabled"):
        crops.encode(pinhole, boxes)
    # An image of another size than the camera's: the node's reason, not a crash.
    out = crops.crops(pinhole, np.zeros((10, 10), dtype=np.uint8), boxes)
    assert out["sparse"].shape[0] == 1


def test_empty_boxes_give_empty_arrays(pinhole):
    out = kpe_node.Encoder({"mode": "both"}).encode(pinhole, np.zeros((0, 4)))
    assert out["sparse"].shape == (0, 80) and out["dense"].shape[0] == 0


def test_dense_angles_in_the_paper_s_shapes(pinhole):
    enc = kpe_node.Encoder({"dense.width": 6, "dense.height": 4, "lens": "pinhole"})
    boxes = np.array([[100.0, 50.0, 300.0, 200.0]])
    out = enc.dense_angles(pinhole, boxes)
    assert out["angles"].shape == (1, 2, 6, 4)
    # The paper's loaders: pixel centres of the grid, meshgrid(..., indexing='ij'), x first.
    xs = 100.0 + (np.arange(6) + 0.5) * 200.0 / 6
    ys = 50.0 + (np.arange(4) + 0.5) * 150.0 / 4
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    want = np.stack([np.arctan2(gx - 320.0, 500.0), np.arctan2(gy - 240.0, 480.0)])
    np.testing.assert_allclose(out["angles"][0], want, atol=1e-7)
    padded = enc.dense_angles(pinhole, boxes, pad_to=8)
    assert padded["angles"].shape == (1, 2, 8, 8) and padded["mask"].shape == (1, 8, 8)
    assert padded["mask"][0, :6, :4].all() and padded["mask"][0].sum() == 24
    assert np.array_equal(padded["angles"][0, :, :6, :4], out["angles"][0])
    assert not padded["angles"][0, :, 6:, :].any()
    with pytest.raises(ValueError, match="pad_to 3"):
        enc.dense_angles(pinhole, boxes, pad_to=3)
