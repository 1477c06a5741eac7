# Egocentric hand-object pose on ARCTIC: each detection's 224x224 crop (the network's input)
# with the sparse KPE of its box, in shared memory for a local PyTorch process.
kpe_encoder:
  ros__parameters:
    mode: sparse
    encoding: kpe
    num_frequencies: 4
    crops:
      enabled: true
      height: 224
      width: 224
    sync:
      slop_ms: 0.0
      queue_size: 10
    transport:
      ros2: true
      iceoryx2: true
    iceoryx2:
      service: kpe/arctic
      buffer_size: 4
