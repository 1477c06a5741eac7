# The positional encodings of all boxes of one camera frame.

std_msgs/Header header    # the detections' header (stamp and frame of the camera)
uint32 image_width        # published image width in pixels
uint32 image_height       # published image height in pixels
float64 fx                # effective focal length x of the published image (after binning and roi), pixels
float64 fy                # effective focal length y, pixels
float64 cx                # effective principal point x, pixels
float64 cy                # effective principal point y, pixels
string distortion_model   # the CameraInfo's model as received; "" when the pinhole path was used
string encoding           # kpe | image_location | camconv | ray
string dense_layout       # chw | hwc
uint8 num_frequencies     # L: frequencies 2^0 .. 2^(L-1)
RoiEncoding[] rois        # one per encoded box, in detection order
