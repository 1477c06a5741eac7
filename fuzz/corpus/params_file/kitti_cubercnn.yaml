# Cube R-CNN-style 3D detection on KITTI (Prakash et al., ECCV 2024, sec. 5): sparse KPE of
# each 2D detection's centre and corners, appended to the ROI features of the 3D head.
# KITTI images are published rectified, so P is the camera model.
kpe_encoder:
  ros__parameters:
    mode: sparse
    encoding: kpe
    num_frequencies: 4
    sparse_points: center_corners
    image_is_rectified: true
    clip_boxes: true
    camera_info_policy: latest
    qos:
      input: reliable
