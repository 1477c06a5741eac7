# The positional encoding of one detection box (one region of interest).

string id                 # Detection2D.id, or the detection's index as text when that is empty
float64 x_min             # left edge of the box used, published-image pixels (after clipping)
float64 y_min             # top edge
float64 x_max             # right edge
float64 y_max             # bottom edge
bool clipped              # true when the detector's box was clipped to the image
float32[] angles          # theta_x, theta_y of the centre, then of corners (x0,y0) (x0,y1) (x1,y0) (x1,y1); radians, 10 values
float32[] sparse          # sparse encoding: 20 L values (4 L with sparse_points center); empty when not requested
uint32 dense_channels     # C of the dense encoding (4 L for kpe and image_location, 6 camconv, 3 ray); 0 when off
uint32 dense_height       # H of the dense grid; 0 when off
uint32 dense_width        # W of the dense grid; 0 when off
float32[] dense           # dense encoding, C * H * W values in the array's dense_layout; empty when off
sensor_msgs/Image crop    # the box resized to the dense grid; empty (0 x 0) when crops are off
