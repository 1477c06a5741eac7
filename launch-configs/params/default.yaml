# Every kpe_node parameter at its default value (SPEC section 5), written from the parameter
# table in src/config/parameter_table.rs. Copy it and change what you need; a parameter left
# out keeps its default. Nested names are dotted in ROS 2: `dense: {height: 7}` here is
# `-p dense.height:=7` on the command line. "start-up" parameters are fixed while the node
# runs (ros2 param set refuses them).
kpe_encoder:
  ros__parameters:
    # sparse | dense | both. What to compute per box: sparse (centre and 4 corners), dense (a grid over the box), or both.
    mode: sparse
    # kpe | image_location | camconv | ray. kpe (sinusoids of viewing angles), image_location (of normalised pixel coordinates), camconv (dense only), ray (unit rays).
    encoding: kpe
    # 1..16. Frequencies per angle, 2^0 .. 2^(L-1).
    num_frequencies: 4
    # center_corners | center. The sparse points: centre and corners, or the centre alone.
    sparse_points: center_corners
    dense:
      # 1..4096. Dense grid rows (the crop's rows when crops are on).
      height: 7
      # 1..4096. Dense grid columns.
      width: 7
      # bool. Sample on the box edges (true) or at cell centres (false).
      align_corners: false
      # chw | hwc. Dense block layout.
      layout: chw
    # auto | pinhole. auto: undistort with CameraInfo's model; pinhole: ignore distortion (the paper's formula).
    lens: auto
    # bool. The image is rectified: use P instead of K and D.
    image_is_rectified: false
    # bool. Alias of roi.outside: true is clip, false is keep.
    clip_boxes: true
    camconv:
      # > 0. Cam-Conv's normalisation of centred pixel coordinates.
      scale: 320.0
    roi:
      # stretch | square | grid. The region's shape: the box (stretch), a square of its longer side, or the grid's aspect.
      aspect: stretch
      # 0.05..20. Both sides of the region multiplied by this, about the box's centre.
      scale: 1.0
      # clip | keep | paper. A region past the image: clip it, keep it (crop padded), or paper (crop padded, encodings clipped).
      outside: clip
    crops:
      # bool. start-up. Crop and resize each box from the image; the dense grid is then the crop's pixel grid.
      enabled: false
      # 1..4096. Crop rows.
      height: 224
      # 1..4096. Crop columns.
      width: 224
      # 0..65535. Every channel of crop samples outside the image (keep and paper); 8-bit crops saturate at 255.
      pad_value: 0
      # bilinear | bicubic | area. bilinear, bicubic (Keys a = -0.75, OpenCV's INTER_CUBIC) or area (box filter when shrinking).
      interpolation: bilinear
      # image | tensor. Crops in shared memory: image (bytes) or tensor (float32 CHW RGB or mono, normalised); messages keep the image.
      format: image
      # 3 numbers. Per-channel mean (R, G, B; mono uses the first) subtracted from pixel / max in tensors.
      mean: [0.0, 0.0, 0.0]
      # 3 numbers, each > 0. Per-channel standard deviation the tensor divides by (each > 0).
      std: [1.0, 1.0, 1.0]
    # latest | exact. start-up. latest (camera info is often latched) or exact (the detections' own stamp).
    camera_info_policy: latest
    # file:// URL or empty. start-up. Calibration YAML used until a CameraInfo arrives.
    camera_info_url: ''
    sync:
      # >= 0. start-up. Image to detections stamp tolerance in ms; 0 means exact.
      slop_ms: 0.0
      # 1..1000. start-up. Messages kept per input; the oldest is dropped and counted when full.
      queue_size: 10
    # raw | compressed. start-up. How images arrive, as image_transport names it: raw (sensor_msgs/Image on topics.image) or compressed (sensor_msgs/CompressedImage, JPEG or PNG, on <topics.image>/compressed).
    image_transport: raw
    topics:
      # topic name. start-up. Input image (only with crops).
      image: /camera/image_raw
      # topic name. start-up. Input sensor_msgs/CameraInfo.
      camera_info: /camera/camera_info
      # topic name. start-up. Input vision_msgs/Detection2DArray.
      detections: /detections
      # topic name. start-up. Output kpe_msgs/RoiEncodingArray.
      output: /kpe/encodings
    qos:
      # sensor_data | reliable. start-up. Input QoS: sensor_data (best effort) or reliable.
      input: sensor_data
      # 1..10000. start-up. History depth of the input subscriptions.
      input_depth: 10
      # keep_last | keep_all. start-up. keep_last (a newer frame replaces the oldest, acknowledged or not) or keep_all.
      output_history: keep_last
      # 1..10000. start-up. Frames the output keeps for repairs (keep_all: unacknowledged ones).
      output_depth: 30
    transport:
      # bool. start-up. Publish kpe_msgs/RoiEncodingArray over ROS 2.
      ros2: true
      # bool. start-up. Publish each frame to iceoryx2 shared memory.
      iceoryx2: false
    iceoryx2:
      # service name. start-up. Shared-memory publish-subscribe service.
      service: kpe/encodings
      # 1..1024. start-up. Shared-memory subscribers the service admits.
      max_subscribers: 8
      # 1..1024. start-up. Samples kept per shared-memory subscriber.
      buffer_size: 2
    limits:
      # 1..1048576. Boxes per frame; extra ones are dropped and counted.
      max_rois: 4096
      # 1024..1099511627776. Cap on one frame's output; boxes beyond it are dropped and counted.
      max_frame_bytes: 268435456
      # 1024..1099511627776. Largest input message or MCAP record accepted.
      max_message_bytes: 268435456
      # 1..1099511627776. Most pixels a compressed image may decode to (width x height, read from its header before anything is allocated); a bigger one is a counted problem and its frame goes out without crops.
      max_image_pixels: 64000000
    # bool. Stamp diagnostics and rosout from /clock (rosgraph_msgs/msg/Clock) and give rates per simulated second; subscribed at start-up (managed: at configure); output stamps are always the inputs'.
    use_sim_time: false
    annotations:
      # bool. start-up. Write /kpe/annotations (foxglove_msgs/msg/ImageAnnotations: each ROI's outline and label) next to the encodings; replay and demo default to true.
      enabled: false
