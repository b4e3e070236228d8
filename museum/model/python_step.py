"""The plain-Python potential-field step: the yardstick ``python -m museum.bench`` times the kernel against.

The model's step in apf mode (every weight 1), written as one would in plain Python: lists of floats, the
``math`` module, every robot against every robot and target. It keeps none of the kernel's bookkeeping (no
metrics, observation masks, conflicts or learning) and none of the readable twin's (``museum.model.reference``
builds a record per robot and step), so it is the fastest honest plain-Python form of the step, and the
kernel's rate against it is a conservative multiple. ``tests/model/test_kernel.py`` holds it to the readable
twin's apf steps bit for bit, so it is the same model.

Only what the bench runs is covered: random-walk targets, no inertia (M1), no body contact (M2).
"""

from __future__ import annotations

import math

import numpy as np

from museum.model.kernel_data import RANDOM_WALK, KernelParams
from museum.model.reference import reflect


class PlainWorld:
    """Positions and headings as Python lists (updated in place by ``python_steps``)."""

    def __init__(self, robot_xy, wander_heading, speed, target_xy, target_heading) -> None:
        self.rx, self.ry = [float(v) for v in robot_xy[:, 0]], [float(v) for v in robot_xy[:, 1]]
        self.heading = [float(v) for v in wander_heading]
        self.speed = [float(v) for v in speed]
        self.tx, self.ty = [float(v) for v in target_xy[:, 0]], [float(v) for v in target_xy[:, 1]]
        self.target_heading = [float(v) for v in target_heading]


def plain_episode(
    cfg, episode: int
) -> tuple[KernelParams, PlainWorld, np.random.Generator, np.random.Generator]:
    """Episode ``episode`` of ``cfg`` before step 0, from the same scene and streams as
    ``museum.model.episode.run_episode``: (params, world, wander stream, target stream) for ``python_steps``."""
    from museum.config import speed_factors
    from museum.model.episode import episode_streams, initial_scene, kernel_params

    streams = episode_streams(cfg.seed, episode)
    scene = initial_scene(cfg, streams)
    speed = np.asarray(speed_factors(cfg)) * cfg.scenario.robot_speed
    world = PlainWorld(scene.robot_xy, scene.wander_heading, speed, scene.target_xy, scene.target_heading)
    return kernel_params(cfg), world, streams.wander, streams.targets


def check_supported(p: KernelParams) -> None:
    """ValueError unless the step covers these parameters."""
    if p.target_motion != RANDOM_WALK or p.max_accel > 0.0 or p.max_turn_rate > 0.0 or p.contact_push:
        raise ValueError(
            "the plain-Python step covers random-walk targets without inertia or body contact only"
        )


def python_steps(
    p: KernelParams,
    steps: int,
    world: PlainWorld,
    rng_wander: np.random.Generator,
    rng_targets: np.random.Generator,
) -> None:
    """Run ``steps`` apf steps: every robot's force from the positions at the start of the step (target pulls
    in target order, robot pushes in robot order, walls, wander while it sees no target), its velocity, then
    every robot moves and every target takes its random-walk step (each drawing its noise in that order)."""
    check_supported(p)
    sqrt, cos, sin = math.sqrt, math.cos, math.sin
    rx, ry, heading, speed = world.rx, world.ry, world.heading, world.speed
    tx, ty, target_heading = world.tx, world.ty, world.target_heading
    n_r, n_t = len(rx), len(tx)
    contact = 2.0 * p.radius
    sense_r, robot_r, gain = p.sense_radius, p.robot_sense_radius, p.robot_repulsion_gain
    repel_below, full_at = p.attract_repel_below, p.attract_full_at
    wall_range, wall_gain, arena = p.wall_range, p.wall_gain, p.arena
    lo, hi = p.radius, p.arena - p.radius
    dt, wander_gain, full_speed_force = p.dt, p.wander_gain, p.full_speed_force
    wander_sd, target_sd, step = p.wander_turn_noise, p.target_heading_noise, p.target_speed * p.dt
    for _ in range(steps):
        # one draw of each stream per step, as many values as the kernel's scalar draws in that order
        wander_noise = rng_wander.standard_normal(n_r).tolist()
        target_noise = rng_targets.standard_normal(n_t).tolist()
        vx, vy = [0.0] * n_r, [0.0] * n_r
        for i in range(n_r):
            x, y = rx[i], ry[i]
            fx = fy = 0.0
            seen = 0
            for j in range(n_t):
                dx, dy = tx[j] - x, ty[j] - y
                d = sqrt(dx * dx + dy * dy)
                if d < sense_r:
                    seen += 1
                    if d > 0.0:
                        if d >= repel_below:
                            pull = (d - repel_below) / (full_at - repel_below) if d < full_at else 1.0
                        elif repel_below <= contact:
                            pull = -1.0
                        else:
                            pull = max(-1.0, (d - repel_below) / (repel_below - contact))
                        g = 1.0 * pull / d
                        fx += g * dx
                        fy += g * dy
            for m in range(n_r):
                if m != i:
                    dx, dy = x - rx[m], y - ry[m]
                    d = sqrt(dx * dx + dy * dy)
                    if 0.0 < d < robot_r:
                        g = gain * min(1.0, (robot_r - d) / (robot_r - contact)) / d
                        fx += g * dx
                        fy += g * dy
            if x < wall_range:
                fx += wall_gain * (wall_range - x) / wall_range
            if arena - x < wall_range:
                fx -= wall_gain * (wall_range - (arena - x)) / wall_range
            if y < wall_range:
                fy += wall_gain * (wall_range - y) / wall_range
            if arena - y < wall_range:
                fy -= wall_gain * (wall_range - (arena - y)) / wall_range
            if seen == 0:
                fx, fy = fx + wander_gain * cos(heading[i]), fy + wander_gain * sin(heading[i])
            norm = sqrt(fx * fx + fy * fy)
            scale = speed[i] / max(norm, full_speed_force) if norm > 1e-12 else 0.0
            vx[i], vy[i] = scale * fx, scale * fy
        for i in range(n_r):
            x, y = rx[i] + vx[i] * dt, ry[i] + vy[i] * dt
            h = heading[i] + wander_sd * wander_noise[i]
            if x < lo or x > hi:
                x = min(max(x, lo), hi)
                h = math.pi - h
            if y < lo or y > hi:
                y = min(max(y, lo), hi)
                h = -h
            rx[i], ry[i], heading[i] = x, y, h
        for j in range(n_t):
            h = target_heading[j] + target_sd * target_noise[j]
            tx[j], ty[j], target_heading[j] = reflect(tx[j] + step * cos(h), ty[j] + step * sin(h), h, lo, hi)
