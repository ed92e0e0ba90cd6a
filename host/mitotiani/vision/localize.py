"""Robots' floor poses from camera frames: ArUco detection in regions of interest around
each robot's predicted position (a full-frame pass now and then, and while a robot is
lost), marker poses on the marker plane, then the per-robot filters."""
from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Sequence

import numpy as np

from .detect import MarkerDetector, marker_poses
from .errors import VisionError
from .frame_checks import check_image, check_timestamp
from .geometry import PlaneMapping
from .marker_placement import axle_poses
from .refine import MarkerRefiner
from .sources import Frame
from .track import Tracker, TrackerSettings, TrackState


@dataclass(frozen=True)
class LocalizerSettings:
    full_frame_every: int = 30        # frames between full-frame passes while all are tracked
    lost_search_every: int = 3        # frames between full-frame passes while one is lost
    roi_margin_m: float = 0.05        # search region = marker + this + predicted uncertainty
    max_speed_m_s: float = 1.0        # bounds the region's growth between frames
    max_growth_m: float = 0.25        # ... and over time: a lost robot is looked for near
                                      # where it vanished, the full frame covers the rest
    use_roi: bool = True              # False: full-frame detection every time, no edge
                                      # tracking (the reference)
    refine: bool = True               # follow tracked markers by edge refinement
    tracker: TrackerSettings = field(default_factory=TrackerSettings)


@dataclass
class LocalizerResult:
    poses: np.ndarray                 # (n, 3) filtered x, y, theta of the axle centres
                                      # (NaN: never seen)
    valid: np.ndarray                 # (n,) measured now, or coasting on a velocity
    lost: np.ndarray                  # (n,) = ~valid: stop these robots
    state: np.ndarray                 # (n,) TrackState: why a pose is valid or not
    measured: np.ndarray              # (n,) a detection was accepted this frame
    raw: np.ndarray                   # (n, 3) this frame's marker poses, as measured:
                                      # no placement applied (NaN: none)
    full_frame: bool                  # this frame used the full-frame pass
    stats: dict


def check_marker_ids(marker_ids: Sequence[int], detector: MarkerDetector) -> np.ndarray:
    ids = np.asarray(list(marker_ids))
    size = detector.dictionary.bytesList.shape[0]
    if ids.ndim != 1 or len(ids) == 0:
        raise VisionError("marker ids: need one marker id per robot")
    for k, i in enumerate(ids):
        if not float(i).is_integer() or not 0 <= int(i) < size:
            raise VisionError(f"marker ids[{k}] = {i}: not in the dictionary (0..{size - 1})")
    uniq, counts = np.unique(ids.astype(int), return_counts=True)
    if (counts > 1).any():
        raise VisionError(f"marker ids: {uniq[counts > 1].tolist()} used by more than one robot; "
                          "give every robot its own marker")
    return ids.astype(int)


def check_placements(placements, n: int) -> np.ndarray | None:
    if placements is None:
        return None
    p = np.asarray(placements, float)
    if p.shape != (n, 3):
        raise VisionError(f"marker placements: need (dx, dy, rotation) for each of the {n} robots, "
                          f"got shape {p.shape}")
    bad = np.flatnonzero(~np.isfinite(p).all(axis=1))
    if len(bad):
        raise VisionError(f"marker placements[{bad[0]}] = {p[bad[0]].tolist()}: not finite")
    return p


class Localizer:
    """placements: (n, 3) dx, dy, rotation of each robot's marker on its body (from
    `mitotiani calibrate markers`); the filters track the markers and the poses given out
    are the axle centres'. None: every marker sits on its axle centre."""

    def __init__(self, mapping: PlaneMapping, marker_ids: Sequence[int], *,
                 marker_height_m: float, marker_size_m: float, dictionary: str = "DICT_4X4_50",
                 settings: LocalizerSettings = LocalizerSettings(),
                 placements: np.ndarray | None = None):
        self.mapping, self.settings = mapping, settings
        self.detector = MarkerDetector(dictionary)
        self.marker_ids = check_marker_ids(marker_ids, self.detector)
        self.height_m, self.size_m = float(marker_height_m), float(marker_size_m)
        self.n = len(self.marker_ids)
        self.placements = check_placements(placements, self.n)
        self._robot_of = np.full(self.detector.dictionary.bytesList.shape[0], -1)
        self._robot_of[self.marker_ids] = np.arange(self.n)
        self.tracker = Tracker(self.n, settings.tracker)
        self.refiner = MarkerRefiner(mapping, self.detector.dictionary, self.marker_ids)
        if settings.refine:
            mapping.undistort_fast(np.zeros((1, 2)))  # build the lens map now, not mid-run
        self.frames = 0
        self._since_full = 10 ** 9
        self.totals = {"frames": 0, "full_frame_passes": 0, "detections": 0,
                       "refined": 0, "unknown_ids": 0, "rejected": 0}

    def _search_regions(self, t: float) -> np.ndarray:
        """(n, 4) pixel boxes around each robot's predicted marker, from projecting a
        square of half-side (marker half-diagonal + margin + uncertainty)."""
        pred = self.tracker.predict(t)
        dt = self.tracker.elapsed(t)
        grow = np.minimum(np.minimum(3 * self.tracker.position_sigma(t), self.settings.max_speed_m_s * dt),
                          self.settings.max_growth_m)
        half = self.size_m / np.sqrt(2) + self.settings.roi_margin_m + grow
        sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
        xy = pred[:, None, :2] + half[:, None, None] * sq
        pts = np.concatenate([xy, np.full((self.n, 4, 1), self.height_m)], axis=2)
        px = self.mapping.project(np.nan_to_num(pts).reshape(-1, 3)).reshape(self.n, 4, 2)
        return np.c_[np.floor(px.min(axis=1)), np.ceil(px.max(axis=1)) + 1].astype(int)

    def _predicted_corners(self, t: float, which: np.ndarray) -> np.ndarray:
        """(m, 4, 2) distorted pixels of the markers' corners at the predicted poses."""
        pose = self.tracker.predict(t)[which]
        h = self.size_m / 2
        local = np.array([[-h, h], [h, h], [h, -h], [-h, -h]])
        c, s = np.cos(pose[:, 2])[:, None], np.sin(pose[:, 2])[:, None]
        x = pose[:, 0, None] + c * local[:, 0] - s * local[:, 1]
        y = pose[:, 1, None] + s * local[:, 0] + c * local[:, 1]
        pts = np.stack([x, y, np.full_like(x, self.height_m)], axis=-1).reshape(-1, 3)
        return self.mapping.project(pts).reshape(-1, 4, 2)

    def update(self, frame: Frame) -> LocalizerResult:
        if not isinstance(frame, Frame):
            raise VisionError(f"no frame (got {type(frame).__name__}): a source's read() returns "
                              "None when it has no more frames; stop there")
        s, intr = self.settings, self.mapping.intrinsics
        # Both checked before anything changes: a refused frame leaves the state as it was.
        t = check_timestamp(frame.timestamp_s, self.tracker.last_t)
        check_image(frame.image, intr.width, intr.height)
        tracked = self.tracker.tracked
        self._since_full += 1
        full = (not s.use_roi or self._since_full >= s.full_frame_every
                or (not tracked.all() and self._since_full >= s.lost_search_every))
        raw = np.full((self.n, 3), np.nan)
        refined = 0
        if s.refine and s.use_roi:
            # Every tracked robot, coasting ones too, full-frame pass or not: a marker that
            # only edge tracking can follow (a covered corner) would otherwise be dropped
            # by the next pass that misses it, and never picked up again.
            which = np.flatnonzero(tracked)
            ref, ok = self.refiner.refine(self.detector.grey(frame.image),
                                          self._predicted_corners(t, which), which)
            if ok.any():
                raw[which[ok]] = marker_poses(ref[ok], self.mapping, self.height_m)
            refined = int(ok.sum())
        if full:
            corners, ids = self.detector.detect(frame.image)
            self._since_full = 0
        else:
            # Tracked robots not refined, and lost ones where they were last seen (an
            # occluder that moves away: found again on the first frame, not at the next
            # full pass).
            search = (tracked | ~np.isnan(self.tracker.value[:, 0])) & np.isnan(raw[:, 0])
            corners, ids = ((self.detector.detect_in(frame.image, self._search_regions(t)[search]))
                            if search.any() else (np.zeros((0, 4, 2)), np.zeros(0, int)))
        robot = self._robot_of[ids] if len(ids) else np.zeros(0, int)
        known = robot >= 0
        if known.any():
            fresh = np.isnan(raw[robot[known], 0])  # a refined robot keeps its refinement
            raw[robot[known][fresh]] = marker_poses(corners[known][fresh], self.mapping, self.height_m)
        accepted, rejected = self.tracker.update(t, raw)
        state = self.tracker.state()
        valid = state <= TrackState.COASTING
        stats = {"detections": int(known.sum()), "refined": refined, "unknown_ids": int((~known).sum()),
                 "rejected": int(rejected.sum()), "full_frame": bool(full)}
        self.frames += 1
        tot = self.totals
        tot["frames"] += 1
        tot["full_frame_passes"] += int(full)
        for key in ("detections", "refined", "unknown_ids", "rejected"):
            tot[key] += stats[key]
        poses = self.tracker.poses()
        if self.placements is not None:
            poses = axle_poses(poses, self.placements)
        return LocalizerResult(poses=poses, valid=valid, lost=~valid, state=state,
                               measured=accepted, raw=raw, full_frame=full, stats=stats)
