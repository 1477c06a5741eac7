# Every kpe_node parameter with its default value (SPEC §5). Copy this file and change what
# you need; a parameter left out keeps its default. Nested names are dotted in ROS 2:
# `dense: {height: 7}` here is `-p dense.height:=7` on the command line.
# Parameters marked "start-up" are fixed while the node runs (ros2 param set refuses them).
kpe_encoder:
  ros__parameters:
    # What to compute per box: sparse (centre + 4 corners), dense (a grid over the box), or both.
    mode: sparse
    # kpe (sinusoids of viewing angles) | image_location (sinusoids of normalised pixel
    # coordinates) | camconv (dense only) | ray (unit ray components).
    encoding: kpe
    # Frequencies per angle, 2^0 .. 2^(L-1); 1..16.
    num_frequencies: 4
    # center_corners (5 points) | center.
    sparse_points: center_corners
    dense:
      height: 7              # grid rows, 1..4096 (the crop's rows when crops are on)
      width: 7               # grid columns, 1..4096
      align_corners: false   # sample at cell centres (false) or on the box edges (true)
      layout: chw            # chw | hwc
    # auto: undistort with CameraInfo's model; pinhole: ignore distortion.
    lens: auto
    # The image topic is already rectified: use P instead of K and D.
    image_is_rectified: false
    # Clip boxes to the image (flagged in the output) instead of encoding outside it.
    clip_boxes: true
    camconv:
      scale: 320.0           # > 0
    crops:
      enabled: false         # start-up. The dense grid is then the crop's pixel grid.
      height: 224
      width: 224
    # latest (camera info is often latched) | exact (same stamp as the detections). start-up.
    camera_info_policy: latest
    # file:///path/calib.yaml, used until a CameraInfo arrives. start-up.
    camera_info_url: ""
    sync:
      slop_ms: 0.0           # image <-> detections stamp tolerance; 0 = exact. start-up.
      queue_size: 10         # per input, 1..1000; the oldest is dropped when full. start-up.
    topics:                  # start-up (remap with -r from:=to as well)
      image: /camera/image_raw
      camera_info: /camera/camera_info
      detections: /detections
      output: /kpe/encodings
    qos:
      input: sensor_data     # sensor_data (best effort, keep last 5) | reliable. start-up.
    transport:
      ros2: true             # publish kpe_msgs/RoiEncodingArray. start-up.
      iceoryx2: false        # also publish to shared memory. start-up.
    iceoryx2:
      service: kpe/encodings # start-up
      max_subscribers: 8     # start-up
      buffer_size: 2         # samples kept per subscriber; start-up
    limits:
      max_rois: 4096                 # boxes per frame; extra ones are dropped and counted
      max_frame_bytes: 268435456     # cap on one frame's output (256 MiB)
      max_message_bytes: 268435456   # largest input message or MCAP record (256 MiB)
    # Accepted as every ROS 2 node does; kpe_node's output stamps are always the inputs'.
    use_sim_time: false
