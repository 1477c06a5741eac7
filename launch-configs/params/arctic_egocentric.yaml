# Egocentric hand-object pose on ARCTIC, as the KPE paper trained it (Prakash, Gupta & Gupta,
# ECCV 2024; its published crop_and_pad with scale 1.5): a square of 1.5 x the box's longer
# side around the box centre, zero padding past the image, bicubic resampling to 224 x 224,
# ImageNet normalisation, and the sparse KPE of that square clipped to the image. The crops
# go to shared memory as float32 (N, 3, 224, 224) tensors for a local PyTorch process; the
# ROS message keeps the uint8 crop.
kpe_encoder:
  ros__parameters:
    mode: sparse
    encoding: kpe
    num_frequencies: 4
    roi:
      aspect: square
      scale: 1.5
      outside: paper
    crops:
      enabled: true
      height: 224
      width: 224
      interpolation: bicubic
      pad_value: 0
      format: tensor
      mean: [0.485, 0.456, 0.406]
      std: [0.229, 0.224, 0.225]
    sync:
      slop_ms: 0.0
      queue_size: 10
    transport:
      ros2: true
      iceoryx2: true
    iceoryx2:
      service: kpe/arctic
      buffer_size: 4
