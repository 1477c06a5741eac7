"""Message definitions (field lists) of the ROS 2 types the tests write, and an f64
evaluation of SPEC §2-§3 written independently of kpe_node."""

import math

TIME = "int32 sec\nuint32 nanosec\n"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
SEP = "=" * 80 + "\n"

CAMERA_INFO = (
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\n"
    "float64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi\n"
    + SEP + "MSG: std_msgs/Header\n" + HEADER
    + SEP + "MSG: builtin_interfaces/Time\n" + TIME
    + SEP + "MSG: sensor_msgs/RegionOfInterest\n"
    "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"
)

IMAGE = (
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n"
    "uint32 step\nuint8[] data\n"
    + SEP + "MSG: std_msgs/Header\n" + HEADER
    + SEP + "MSG: builtin_interfaces/Time\n" + TIME
)

COMPRESSED_IMAGE = (
    "std_msgs/Header header\nstring format\nuint8[] data\n"
    + SEP + "MSG: std_msgs/Header\n" + HEADER
    + SEP + "MSG: builtin_interfaces/Time\n" + TIME
)

DETECTION_2D_ARRAY = (
    "std_msgs/Header header\nDetection2D[] detections\n"
    + SEP + "MSG: std_msgs/Header\n" + HEADER
    + SEP + "MSG: builtin_interfaces/Time\n" + TIME
    + SEP + "MSG: vision_msgs/Detection2D\n"
    "std_msgs/Header header\nObjectHypothesisWithPose[] results\nBoundingBox2D bbox\nstring id\n"
    + SEP + "MSG: vision_msgs/ObjectHypothesisWithPose\n"
    "ObjectHypothesis hypothesis\ngeometry_msgs/PoseWithCovariance pose\n"
    + SEP + "MSG: vision_msgs/ObjectHypothesis\nstring class_id\nfloat64 score\n"
    + SEP + "MSG: geometry_msgs/PoseWithCovariance\nPose pose\nfloat64[36] covariance\n"
    + SEP + "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n"
    + SEP + "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
    + SEP + "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
    + SEP + "MSG: vision_msgs/BoundingBox2D\nPose2D center\nfloat64 size_x\nfloat64 size_y\n"
    + SEP + "MSG: vision_msgs/Pose2D\nPoint2D position\nfloat64 theta\n"
    + SEP + "MSG: vision_msgs/Point2D\nfloat64 x\nfloat64 y\n"
)


class Camera:
    """SPEC §2 from a CameraInfo dict-like object."""

    def __init__(self, info):
        bx = info.binning_x or 1
        by = info.binning_y or 1
        roi = info.roi
        fw, fh = (info.width, info.height) if roi.width == 0 or roi.height == 0 else (roi.width, roi.height)
        self.w, self.h = fw // bx, fh // by
        k = list(info.k)
        self.fx, self.fy = k[0] / bx, k[4] / by
        self.cx, self.cy = (k[2] - roi.x_offset) / bx, (k[5] - roi.y_offset) / by
        self.model = info.distortion_model
        self.d = [float(x) for x in info.d]
        self.beyond = 0  # points mapped to the fold's edge
        if not any(self.d):
            self.d = []

    def _radtan(self, x, y):
        k = (self.d + [0.0] * 8)[:8]
        r2 = x * x + y * y
        rad = (1 + k[0] * r2 + k[1] * r2**2 + k[4] * r2**3) / (1 + k[5] * r2 + k[6] * r2**2 + k[7] * r2**3)
        return x * rad + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x), y * rad + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y

    def _fold(self, slope, cap, bad=None):
        """SPEC §2's fold: the first radius (theta) in (0, cap] where `slope`, the profile's
        derivative, is <= 0 (or `bad` holds: a rational denominator <= 0), `cap` if none;
        a scan in 1e-4 steps, then bisection to 1e-15 (computed once per camera)."""
        if getattr(self, "_top", None) is None:
            stop = lambda r: slope(r) <= 0 or (bad is not None and bad(r))
            r = 0.0
            while r < cap and not stop(r + 1e-4):
                r += 1e-4
            if r >= cap:
                self._top = cap
            else:
                lo, hi = r, r + 1e-4
                for _ in range(80):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if stop(mid) else (mid, hi)
                self._top = hi
        return self._top

    def ray(self, u, v):
        """Unit-free ray (X, Y, Z), or None where no physical inverse exists."""
        xd, yd = (u - self.cx) / self.fx, (v - self.cy) / self.fy
        if not self.d:
            return xd, yd, 1.0
        rd = math.hypot(xd, yd)
        if rd == 0:
            return 0.0, 0.0, 1.0
        if self.model == "equidistant":
            k = self.d
            f = lambda t: t * (1 + k[0] * t**2 + k[1] * t**4 + k[2] * t**6 + k[3] * t**8)
            df = lambda t: 1 + 3 * k[0] * t**2 + 5 * k[1] * t**4 + 7 * k[2] * t**6 + 9 * k[3] * t**8
            top = self._fold(df, math.pi)
            if rd >= f(top):
                # Beyond the fold: its edge, in the point's own direction (SPEC §2).
                self.beyond += 1
                return math.sin(top) * xd / rd, math.sin(top) * yd / rd, math.cos(top)
            lo, hi = 0.0, top
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if f(mid) < rd else (lo, mid)
            t = 0.5 * (lo + hi)
            return math.sin(t) * xd / rd, math.sin(t) * yd / rd, math.cos(t)
        k = (self.d + [0.0] * 8)[:8]
        num = lambda q: 1 + k[0] * q + k[1] * q**2 + k[4] * q**3
        den = lambda q: 1 + k[5] * q + k[6] * q**2 + k[7] * q**3
        prof = lambda r: r * num(r * r) / den(r * r)

        def slope(r):
            # d/dr [r N(r^2) / D(r^2)] has the sign of N D + 2 r^2 (N' D - N D').
            q = r * r
            dn, dd = k[0] + 2 * k[1] * q + 3 * k[4] * q**2, k[5] + 2 * k[6] * q + 3 * k[7] * q**2
            return num(q) * den(q) + 2 * q * (dn * den(q) - num(q) * dd)

        top = self._fold(slope, 100.0, lambda r: den(r * r) <= 0)
        if rd >= prof(top):
            # Beyond the fold: its edge, in the point's own direction (SPEC §2).
            self.beyond += 1
            return xd * top / rd, yd * top / rd, 1.0
        lo, hi = 0.0, top
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if prof(mid) < rd else (lo, mid)
        x, y = xd * lo / rd, yd * lo / rd
        # Newton with a numerical Jacobian from the radial-only start.
        for _ in range(50):
            fx_, fy_ = self._radtan(x, y)
            ex, ey = fx_ - xd, fy_ - yd
            h = 1e-7
            a, b = self._radtan(x + h, y)
            c, e = self._radtan(x, y + h)
            j11, j12, j21, j22 = (a - fx_) / h, (c - fx_) / h, (b - fy_) / h, (e - fy_) / h
            det = j11 * j22 - j12 * j21
            x -= (j22 * ex - j12 * ey) / det
            y -= (-j21 * ex + j11 * ey) / det
        fx_, fy_ = self._radtan(x, y)
        if abs(fx_ - xd) > 1e-12 or abs(fy_ - yd) > 1e-12 or math.hypot(x, y) >= top:
            return None
        return x, y, 1.0

    def angles(self, u, v):
        r = self.ray(u, v)
        return None if r is None else (math.atan2(r[0], r[2]), math.atan2(r[1], r[2]))


def box_of(det, w, h, clip=True):
    """Detection2D -> (x0, y0, x1, y1, clipped) or None when dropped (SPEC §3)."""
    b = det.bbox
    cx, cy, sx, sy, th = b.center.position.x, b.center.position.y, b.size_x, b.size_y, b.center.theta
    if th != 0:
        c, s = abs(math.cos(th)), abs(math.sin(th))
        hx, hy = (c * sx + s * sy) / 2, (s * sx + c * sy) / 2
    else:
        hx, hy = sx / 2, sy / 2
    box = [cx - hx, cy - hy, cx + hx, cy + hy]
    if not all(math.isfinite(v) for v in box):
        return None
    clipped = False
    if clip:
        lim = [w - 1, h - 1, w - 1, h - 1]
        new = [min(max(v, 0.0), m) for v, m in zip(box, lim)]
        clipped = new != box
        box = new
    if not (box[2] > box[0] and box[3] > box[1]):
        return None
    return (*box, clipped)


def sinusoids(a, L):
    return [f(2**k * x) for k in range(L) for x in a for f in (math.sin, math.cos)]
