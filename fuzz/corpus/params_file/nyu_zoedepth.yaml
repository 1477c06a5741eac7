# ZoeDepth-style monocular depth on NYU Depth v2: dense KPE of the full frame on two grids
# (12x16 and 24x32, the decoder's feature resolutions). Publish one detection covering the
# whole image (centre (320, 240), size 640 x 480) per frame; two nodes, one per grid, each
# started with -r __node:=<section name> (as launch-configs/kpe_node.launch.py does).
kpe_encoder_12x16:
  ros__parameters:
    mode: dense
    encoding: kpe
    num_frequencies: 4
    dense:
      height: 12
      width: 16
      align_corners: false
      layout: chw
    topics:
      output: /kpe/encodings_12x16
    iceoryx2:
      service: kpe/encodings_12x16
kpe_encoder_24x32:
  ros__parameters:
    mode: dense
    encoding: kpe
    num_frequencies: 4
    dense:
      height: 24
      width: 32
      align_corners: false
      layout: chw
    topics:
      output: /kpe/encodings_24x32
    iceoryx2:
      service: kpe/encodings_24x32
