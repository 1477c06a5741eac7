# A robot's camera driver over WiFi, or a fleet's bags: the node beside an image_transport
# driver that publishes JPEG (`<image>/compressed`) and a latched camera info. Crops of the
# paper's recipe for an egocentric or detection network, decoded from the compressed stream;
# the camera info subscription reliable and transient local, so a late-joining node gets the
# calibration the driver published once.
kpe_encoder:
  ros__parameters:
    mode: sparse
    image_transport: compressed
    crops:
      enabled: true
      height: 224
      width: 224
      interpolation: bicubic
    roi:
      aspect: square
      scale: 1.5
      outside: paper
    limits:
      max_image_pixels: 12000000
    qos_overrides:
      /camera/camera_info:
        subscription:
          reliability: reliable
          durability: transient_local
