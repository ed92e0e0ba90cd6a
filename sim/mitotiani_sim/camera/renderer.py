"""The ONE camera renderer: robots' top plates with their ArUco markers, seen by the
simulated overhead camera, with lens distortion, blur, noise and JPEG.

How: textures are planar, so texture -> ideal (undistorted) image is a homography per
robot. Each output pixel (or each of its supersample x supersample sub-samples) is taken
back through the lens (the cached distorted -> ideal map), through the inverse homography
into a texture atlas that was box-filtered once to a sample's footprint, and read there
(area-averaged over the sub-samples): exact distortion, and anti-aliasing without paying
for sub-samples every frame. Only the top plates' bounding boxes are sampled, and only the
robots' boxes degraded, each frame; the rest comes from a cached, degraded background.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from collections.abc import Iterable, Sequence

import cv2
import numpy as np

from mitotiani.robot import RobotDescription, load_robot

from .effects import JPEG_BLOCK, Effects
from .model import CameraModel
from .textures import SIDE_GREY, PlateGeometry, box_prefilter, floor_radiance, plate_texture

# Texture coordinates are exact at pixel centres and interpolated to the sub-samples, so
# only centres far outside a tile may be marked "outside" (a marked centre spoils the
# interpolation next to it); the atlas leaves transparent rows between tiles so that
# centres just outside a tile read nothing from its neighbour.
OUTSIDE_MARGIN = 8   # texels (> texels per pixel for every texture rendered here)
TILE_GAP = 24        # transparent atlas rows between tiles


@dataclass(frozen=True)
class Occluder:
    """Something between the camera and the robots: a polygon in world coordinates
    (k, 3), or an image-space rectangle; drawn with a flat grey level."""

    world_polygon: np.ndarray | None = None
    image_rect: tuple[int, int, int, int] | None = None  # x0, y0, x1, y1 (exclusive)
    grey: float = 90.0

    @classmethod
    def world_rect(cls, x0: float, y0: float, x1: float, y1: float, z: float = 0.5,
                   grey: float = 90.0) -> Occluder:
        corners = np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]], float)
        return cls(world_polygon=corners, grey=grey)

    def polygon_px(self, camera: CameraModel) -> np.ndarray:
        if self.world_polygon is not None:
            poly = np.asarray(self.world_polygon, float)
            # Densify the edges: straight world edges bend through the lens.
            dense = np.concatenate([np.linspace(a, b, 16, endpoint=False)
                                    for a, b in zip(poly, np.roll(poly, -1, axis=0))])
            return camera.project(dense)
        x0, y0, x1, y1 = self.image_rect
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float) - 0.5


def _merge_boxes(boxes: list[list[int]]) -> list[list[int]]:
    """Union overlapping boxes until none overlap (few boxes: quadratic is fine)."""
    boxes = [list(b) for b in boxes]
    merged = True
    while merged:
        merged = False
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                a, b = boxes[i], boxes[j]
                if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]:
                    boxes[i] = [min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3])]
                    del boxes[j]
                    merged = True
                    break
            if merged:
                break
    return boxes


class Renderer:
    """Render robots (poses (n, 3): x, y, theta) carrying markers into camera frames."""

    def __init__(self, camera: CameraModel, marker_ids: Sequence[int], *,
                 robot: RobotDescription | None = None, margin_m: float | None = None,
                 dictionary: int = cv2.aruco.DICT_4X4_50, effects: Effects = Effects(),
                 supersample: int = 1, full_frame_effects: bool = False, seed: int = 0,
                 occluders: Iterable[Occluder] = (), plate_heights_m: Sequence[float] | None = None):
        """plate_heights_m: per marker id, how high its robot's plate really sits above the
        floor (a robot as built, fleet.MarkerPlacement.dz_m); default the description's
        height for all. A localizer that assumes the description's height then sees the
        others' markers with the perspective error a lab would."""
        robot = robot or load_robot()
        g = robot.geometry
        self.camera = camera
        self.effects = effects
        self.supersample = int(supersample)
        self.full_frame_effects = full_frame_effects
        self.occluders = list(occluders)
        self.rng = np.random.default_rng(seed)
        self.dictionary = cv2.aruco.getPredefinedDictionary(dictionary)
        self.plate = PlateGeometry(marker_size_m=g.marker_size_m,
                                   margin_m=g.marker_size_m / 8 if margin_m is None else margin_m,
                                   body_radius_m=g.body_radius_m, height_m=g.height_m)
        ids = [int(i) for i in marker_ids]
        if len(set(ids)) != len(ids):
            raise ValueError(f"Renderer: marker ids must be distinct, got {ids}")
        bad = [i for i in ids if not 0 <= i < self.dictionary.bytesList.shape[0]]
        if bad:
            raise ValueError(f"Renderer: marker ids {bad} are not in the dictionary "
                             f"(0..{self.dictionary.bytesList.shape[0] - 1})")
        self._tile = {mid: k for k, mid in enumerate(ids)}
        heights = np.full(len(ids), g.height_m) if plate_heights_m is None else \
            np.asarray(plate_heights_m, dtype=np.float64).reshape(-1)
        if len(heights) != len(ids) or not (np.isfinite(heights) & (heights > 0)).all():
            raise ValueError(f"Renderer: plate_heights_m needs one height > 0 m per marker id "
                             f"({len(ids)}), got {list(np.atleast_1d(plate_heights_m))}")
        self._heights = heights             # by tile index
        tiles = []
        for mid in ids:
            tex, self.texel_m = plate_texture(self.dictionary, mid, self.plate)
            tiles.append(tex)
        self._tile_size = tiles[0].shape[0] if tiles else 0
        gap = np.zeros((TILE_GAP,) + tiles[0].shape[1:], np.float32) if tiles else None
        atlas = (np.concatenate([x for t in tiles for x in (t, gap)], axis=0) if tiles
                 else np.zeros((1, 1, 2), np.float32))
        self._ideal = camera.ideal_from_pixel_map()
        # Plates look alike everywhere under an overhead camera: filter for the footprint
        # of a plate under the image centre (the lens and perspective change it by ~10 %,
        # far less than the camera's own blur spreads).
        footprint = 1.0
        if tiles:
            centre = camera.project(np.array([[0.0, 0.0, self.plate.height_m]]))[0]
            footprint = self._footprint_texels(self._plate_homographies(np.zeros((1, 3)))[0],
                                               centre)
        # 8-bit premultiplied atlas: fast fixed-point remap, 1/255 coverage steps.
        self._atlas = self._to_atlas(box_prefilter(atlas, footprint / self.supersample))
        self._ideal_u = np.ascontiguousarray(self._ideal[..., 0]).ravel()
        self._ideal_v = np.ascontiguousarray(self._ideal[..., 1]).ravel()
        self._gain = effects.gain_map(camera.width, camera.height)
        self._floor = floor_radiance(camera, self.rng)
        self._floor_degraded = effects.apply(self._floor, self._gain, self.rng)

    # ---- geometry -------------------------------------------------------------------
    def _plate_homographies(self, poses: np.ndarray, heights=None) -> np.ndarray:
        """Ideal-image pixel -> texture coordinate homographies, (n, 3, 3), of plates at
        heights (n,) (default the description's)."""
        n = len(poses)
        s, c = self.texel_m, self._tile_size / 2.0
        # texture (tu, tv, 1) -> robot frame (x forward, y left, 1): y flips image rows.
        A = np.array([[s, 0.0, -s * c], [0.0, -s, s * c], [0.0, 0.0, 1.0]])
        cos, sin = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        # robot frame (x, y, 1) -> world (X, Y, Z) on the plate plane.
        P = np.zeros((n, 3, 3))
        P[:, 0, 0], P[:, 0, 1], P[:, 0, 2] = cos, -sin, poses[:, 0]
        P[:, 1, 0], P[:, 1, 1], P[:, 1, 2] = sin, cos, poses[:, 1]
        P[:, 2, 2] = self.plate.height_m if heights is None else heights
        cam = self.camera
        # world point on the plane -> ideal pixel: K (R X + t) with X = P [x y 1]
        M = cam.R @ P  # (n, 3, 3): columns x, y map; translation needs + t
        M[:, :, 2] += cam.t
        H = cam.K @ M @ A
        return np.linalg.inv(H)

    @functools.cached_property
    def _outline_local(self) -> tuple[np.ndarray, np.ndarray]:
        """Outline points in the robot frame (2k+4, 2) and their heights, k = 16."""
        k = 16
        a = np.linspace(0, 2 * np.pi, k, endpoint=False)
        r = self.plate.body_radius_m
        circ = np.c_[r * np.cos(a), r * np.sin(a)]
        hc = self.plate.marker_size_m / 2 + self.plate.margin_m
        card = np.array([[hc, hc], [-hc, hc], [-hc, -hc], [hc, -hc]])
        local = np.concatenate([circ, circ, card])  # (2k+4, 2)
        z = np.r_[np.zeros(k), np.full(k + 4, self.plate.height_m)]
        return local, z

    def _footprint_texels(self, Hinv: np.ndarray, pixel: np.ndarray) -> float:
        """Texels per side of the distorted pixel at ``pixel`` (x, y) under Hinv (ideal
        image -> texture): the square root of the area ratio, through the lens map."""
        x = int(np.clip(round(float(pixel[0])), 0, self.camera.width - 2))
        y = int(np.clip(round(float(pixel[1])), 0, self.camera.height - 2))
        ideal = self._ideal[[y, y, y + 1], [x, x + 1, x]].astype(np.float64)
        h = np.c_[ideal, np.ones(3)] @ Hinv.T
        tex = h[:, :2] / h[:, 2:]
        return float(np.sqrt(abs(np.linalg.det(np.c_[tex[1] - tex[0], tex[2] - tex[0]]))))

    def _robot_outline_points(self, poses: np.ndarray, heights=None) -> np.ndarray:
        """Body circle at floor and at plate height plus the card corners, (n, 2k+4, 3);
        plates at heights (n,) (default the description's)."""
        local, z = self._outline_local
        cos, sin = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        X = poses[:, 0, None] + cos * local[:, 0] - sin * local[:, 1]
        Y = poses[:, 1, None] + sin * local[:, 0] + cos * local[:, 1]
        Z = np.broadcast_to(z, X.shape)
        if heights is not None:
            Z = np.where(z > 0, np.asarray(heights)[:, None], 0.0)
        return np.stack([X, Y, Z], axis=-1)

    def project(self, points_world: np.ndarray) -> np.ndarray:
        """Ground truth: world points (n, 3) -> distorted pixels (n, 2)."""
        return self.camera.project(points_world)

    def marker_corners_world(self, poses: np.ndarray, marker_ids: Sequence[int] | None = None) -> np.ndarray:
        """The 4 marker corners of each robot in ArUco order (top-left, top-right,
        bottom-right, bottom-left of the marker image), world coordinates (n, 4, 3), at
        the plate heights of marker_ids (default the description's height)."""
        poses = np.asarray(poses, float).reshape(-1, 3)
        h = self.plate.marker_size_m / 2
        local = np.array([[-h, h], [h, h], [h, -h], [-h, -h]])
        cos, sin = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        X = poses[:, 0, None] + cos * local[:, 0] - sin * local[:, 1]
        Y = poses[:, 1, None] + sin * local[:, 0] + cos * local[:, 1]
        z = self.plate.height_m if marker_ids is None else self._heights_of(marker_ids)[:, None]
        return np.stack([X, Y, np.broadcast_to(z, X.shape)], axis=-1)

    def _heights_of(self, marker_ids) -> np.ndarray:
        return self._heights[[self._tile[int(i)] for i in marker_ids]]

    # ---- rendering ------------------------------------------------------------------
    def _sample(self, Hinv: np.ndarray, origins: np.ndarray, size: int,
                tiles: np.ndarray) -> np.ndarray:
        """Area-averaged [grey*alpha, alpha] of size x size pixel patches at origins,
        float32 (n, size, size, 2)."""
        n, ss, T = len(origins), self.supersample, self._tile_size
        stride = T + TILE_GAP
        # Exact texture coordinates at pixel centres (one pixel of rim on each side) ...
        g = size + 2
        cols = np.clip(origins[:, 0, None] - 1 + np.arange(g), 0, self.camera.width - 1)
        rows = np.clip(origins[:, 1, None] - 1 + np.arange(g), 0, self.camera.height - 1)
        at = rows[:, :, None] * self.camera.width + cols[:, None, :]  # (n, g, g) flat pixel index
        u, v = self._ideal_u.take(at), self._ideal_v.take(at)       # contiguous: faster below
        h = Hinv.astype(np.float32)[:, :, :, None, None]
        w = h[:, 2, 0] * u + h[:, 2, 1] * v + h[:, 2, 2]
        tu = (h[:, 0, 0] * u + h[:, 0, 1] * v + h[:, 0, 2]) / w - 0.5
        tv = (h[:, 1, 0] * u + h[:, 1, 1] * v + h[:, 1, 2]) / w - 0.5
        m = OUTSIDE_MARGIN
        outside = (tu < -m) | (tu > T + m) | (tv < -m) | (tv > T + m)
        tu[outside] = -1e5  # beyond the atlas, and so is anything interpolated with it
        tv += (tiles * stride).astype(np.float32)[:, None, None]
        # ... interpolated to the sub-samples: lens and perspective are smooth over a
        # pixel, and resize's half-pixel convention puts sub-sample k of pixel i at
        # i + (k + 0.5) / ss - 0.5.
        big = (g * ss, n * g * ss)
        mu = cv2.resize(tu.reshape(n * g, g), big, interpolation=cv2.INTER_LINEAR)
        mv = cv2.resize(tv.reshape(n * g, g), big, interpolation=cv2.INTER_LINEAR)
        m1, m2 = cv2.convertMaps(mu, mv, cv2.CV_16SC2)
        tex = cv2.remap(self._atlas, m1, m2, cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        tex = np.ascontiguousarray(tex.reshape(n, g * ss, g * ss, 4)[:, ss:-ss, ss:-ss])
        small = cv2.resize(tex.reshape(n * size * ss, size * ss, 4), (size, n * size),
                           interpolation=cv2.INTER_AREA)[..., :2]
        return small.reshape(n, size, size, 2).astype(np.float32) * np.array([1, 1 / 255], np.float32)

    def render(self, poses: np.ndarray, marker_ids: Sequence[int],
               occluders: Iterable[Occluder] = ()) -> np.ndarray:
        """(H, W) uint8 grey frame of robots at poses (n, 3) carrying marker_ids (n,)."""
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        ids = np.asarray(marker_ids, dtype=int).reshape(-1)
        if len(ids) != len(poses):
            raise ValueError(f"render: {len(poses)} poses but {len(ids)} marker ids")
        unknown = [int(i) for i in ids if int(i) not in self._tile]
        if unknown:
            raise ValueError(f"render: marker ids {unknown} were not given to the Renderer")
        cam, W, Hh = self.camera, self.camera.width, self.camera.height
        occl = self.occluders + list(occluders)
        n = len(poses)
        # Bounding boxes of every robot in the distorted image.
        k = 2 * 16 + 4  # outline points per robot
        heights = self._heights_of(ids)
        outline = cam.project(self._robot_outline_points(poses, heights).reshape(-1, 3)).reshape(n, k, 2)
        lo = np.floor(outline.min(axis=1)).astype(int) - 1
        hi = np.ceil(outline.max(axis=1)).astype(int) + 2
        visible = (hi[:, 0] > 0) & (hi[:, 1] > 0) & (lo[:, 0] < W) & (lo[:, 1] < Hh)
        visible &= cam.position[2] > heights
        boxes = self._effect_boxes(lo[visible], hi[visible], occl)
        if self.full_frame_effects:
            boxes = [[0, 0, W, Hh]]
        frame = self._floor_degraded.copy()
        idx = np.flatnonzero(visible)
        patches = None
        if len(idx):
            # Only the top plate is textured: sample its box, not the body's.
            top = outline[idx, len(outline[0]) // 2 - 2:]
            top_lo = np.floor(top.min(axis=1)).astype(int) - 1
            size = int((np.ceil(top.max(axis=1)).astype(int) + 2 - top_lo).max())
            tiles = np.array([self._tile[int(i)] for i in ids[idx]])
            patches = self._sample(self._plate_homographies(poses[idx], heights[idx]), top_lo, size, tiles)
        canvases = []
        for x0, y0, x1, y1 in boxes:
            canvas = self._floor[y0:y1, x0:x1].copy()
            for j, r in enumerate(idx):
                if not (lo[r, 0] < x1 and hi[r, 0] > x0 and lo[r, 1] < y1 and hi[r, 1] > y0):
                    continue
                self._draw_robot(canvas, (x0, y0), outline[r], top_lo[j], patches[j])
            for o in occl:
                poly = o.polygon_px(cam) - [x0, y0]
                cv2.fillPoly(canvas, [np.round(poly * 16).astype(np.int32)], float(o.grey),
                             cv2.LINE_8, shift=4)
            canvases.append(canvas)
        degraded = self.effects.apply_many(canvases, [self._gain[y0:y1, x0:x1]
                                                      for x0, y0, x1, y1 in boxes], self.rng)
        for (x0, y0, x1, y1), region in zip(boxes, degraded):
            frame[y0:y1, x0:x1] = region
        return frame

    def _effect_boxes(self, lo, hi, occluders) -> list[list[int]]:
        W, Hh, m = self.camera.width, self.camera.height, self.effects.margin_px
        boxes = [np.concatenate([lo - m, hi + m], axis=1).reshape(-1, 4)]
        for o in occluders:
            p = o.polygon_px(self.camera)
            boxes.append(np.r_[np.floor(p.min(axis=0)).astype(int) - m,
                               np.ceil(p.max(axis=0)).astype(int) + m][None])
        b = np.concatenate(boxes)
        # Align to the JPEG block grid so that blocks outside the boxes stay untouched.
        lo_px = np.maximum(0, b[:, :2] // JPEG_BLOCK * JPEG_BLOCK)
        hi_px = np.minimum([W, Hh], -(-b[:, 2:] // JPEG_BLOCK) * JPEG_BLOCK)
        keep = (hi_px > lo_px).all(axis=1)
        aligned = np.concatenate([lo_px, hi_px], axis=1)[keep].tolist()
        return _merge_boxes(aligned)

    def _draw_robot(self, canvas, offset, outline_px, origin, patch) -> None:
        """The body's side (hull of floor and top circles), then the top plate."""
        hull = cv2.convexHull(np.round((outline_px - offset) * 16).astype(np.int32))
        cv2.fillConvexPoly(canvas, hull, SIDE_GREY, cv2.LINE_8, shift=4)
        size = patch.shape[0]
        ox, oy = origin[0] - offset[0], origin[1] - offset[1]
        ch, cw = canvas.shape
        x0, y0 = max(0, ox), max(0, oy)
        x1, y1 = min(cw, ox + size), min(ch, oy + size)
        if x1 <= x0 or y1 <= y0:
            return
        p = patch[y0 - oy:y1 - oy, x0 - ox:x1 - ox]
        region = canvas[y0:y1, x0:x1]
        region *= 1.0 - p[..., 1]
        region += p[..., 0]

    def render_plane(self, texture: np.ndarray, texel_m: float, R_plane: np.ndarray,
                     t_plane: np.ndarray) -> np.ndarray:
        """Render a flat printed target (e.g. a ChArUco board) lying in a plane with pose
        world = R_plane @ [x, y, 0] + t_plane, where texture pixel (column j, row i)
        covers plane coordinates [j, j+1) x [i, i+1) times texel_m. (H, W) uint8."""
        tex = np.asarray(texture, np.float32)
        cam = self.camera
        w, h = tex.shape[1], tex.shape[0]
        corners = np.array([[0, 0], [w, 0], [w, h], [0, h]], float) * texel_m
        world = (R_plane[:, :2] @ corners.T).T + t_plane
        px = cam.project(world)
        M = cam.R @ np.c_[R_plane[:, 0], R_plane[:, 1], np.asarray(t_plane, float)]
        M[:, 2] += cam.t
        H = cam.K @ M @ np.diag([texel_m, texel_m, 1.0])
        footprint = self._footprint_texels(np.linalg.inv(H), px.mean(axis=0)) / self.supersample
        # A transparent rim wide enough for the prefilter to spread the edges into.
        pad = int(np.ceil(footprint / 2)) + 1
        padded = np.pad(np.dstack([tex, np.ones_like(tex)]), ((pad, pad), (pad, pad), (0, 0)))
        shift = np.array([[1.0, 0.0, -pad], [0.0, 1.0, -pad], [0.0, 0.0, 1.0]])
        Hinv = np.linalg.inv(H @ shift)
        lo = np.clip(np.floor(px.min(axis=0)).astype(int) - 1, 0, [cam.width, cam.height])
        hi = np.clip(np.ceil(px.max(axis=0)).astype(int) + 2, 0, [cam.width, cam.height])
        canvas = self._floor.copy()
        size = int((hi - lo).max())
        saved = self._atlas, self._tile_size
        try:
            # Reuse the robots' sampler with the target as a one-tile atlas.
            self._atlas = self._to_atlas(box_prefilter(padded, footprint))
            self._tile_size = max(w, h) + 2 * pad
            patch = self._sample(Hinv[None], lo[None], size, np.zeros(1, int))[0]
        finally:
            self._atlas, self._tile_size = saved
        self._composite(canvas, lo, patch)
        return self.effects.apply(canvas, self._gain, self.rng)

    @staticmethod
    def _to_atlas(premultiplied: np.ndarray) -> np.ndarray:
        """uint8 [grey*alpha, alpha, 0, 0]: OpenCV's remap is ~1.5x faster on 4 channels
        than on 2 (vectorised paths)."""
        scale = np.array([1.0, 255.0], np.float32)  # grey*alpha already in 0..255
        two = np.clip(np.rint(premultiplied * scale), 0, 255).astype(np.uint8)
        return np.concatenate([two, np.zeros_like(two)], axis=-1)

    @staticmethod
    def _composite(canvas, origin, patch) -> None:
        size = patch.shape[0]
        ch, cw = canvas.shape
        x1, y1 = min(cw, origin[0] + size), min(ch, origin[1] + size)
        p = patch[:y1 - origin[1], :x1 - origin[0]]
        region = canvas[origin[1]:y1, origin[0]:x1]
        region *= 1.0 - p[..., 1]
        region += p[..., 0]
