"""Contact model cost (sim/mitotiani_sim/contacts.py) per camera frame at 1,000 robots.

Baseline, measured in this run: the plant's own step (plant/kernel.py, motors + bodies +
encoder edges) for the same 1,000 robots, which every period pays anyway. A camera frame
(30 fps) is 3⅓ control periods of 10 ms; times are medians over periods.
Cases: "apart" (robots 0.5 m apart: the broad phase only), "crowd" (0.125 m apart, every
robot driving at the centre: most robots in contact, walls around). The contact time
includes turning the contacts' slides into the motors' loads (Plant.hold).

    .venv/bin/python benchmarks/sim_contacts.py
"""
from __future__ import annotations

import os
import statistics
import time

import numpy as np

from mitotiani.robot import load_robot
from mitotiani_sim.contacts import Contacts
from mitotiani_sim.plant import Plant

N = 1000
PERIOD_US = 10_000
PERIODS_PER_FRAME = 100 / 30


def grid(spacing: float) -> np.ndarray:
    side = int(np.ceil(np.sqrt(N)))
    xy = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:N]
    xy = (xy - (side - 1) / 2) * spacing
    return np.c_[xy, np.arctan2(-xy[:, 1], -xy[:, 0])]          # facing the centre


def measure(spacing: float, periods: int = 60) -> tuple[float, float, int]:
    robot = load_robot()
    pose = grid(spacing)
    plant = Plant(robot, pose)
    side = spacing * np.sqrt(N) + 0.4
    contacts = Contacts(robot.geometry.body_radius_m, walls=(side, side))
    duty = np.full((N, 2), 0.6, np.float32)
    t_plant, t_contacts = [], []
    for p in range(periods):
        t0 = time.perf_counter()
        plant.step(duty, p * PERIOD_US, PERIOD_US)
        t1 = time.perf_counter()
        moved = contacts.resolve(plant.path, plant.pose, p * 0.01)
        if moved is not None:       # as the world does: the tyres that slid load the motors
            plant.hold(*moved, PERIOD_US * 1e-6)
        t2 = time.perf_counter()
        t_plant.append(t1 - t0)
        t_contacts.append(t2 - t1)
    return statistics.median(t_plant[5:]), statistics.median(t_contacts[5:]), contacts.count


def main() -> None:
    print(f"load: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} cores; n = {N}")
    for name, spacing in (("apart", 0.5), ("crowd", 0.125)):
        plant, contact, count = measure(spacing)
        print(f"{name:5s}: contacts {contact * 1e3:6.2f} ms/period = "
              f"{contact * PERIODS_PER_FRAME * 1e3:6.2f} ms/frame; plant step "
              f"{plant * 1e3:6.2f} ms/period: contacts/plant = {contact / plant:5.2f}x; "
              f"{count} contact onsets")


if __name__ == "__main__":
    main()
