"""The per-step traces of a batch's first episodes as long-format frames."""

import numpy as np
import pandas as pd

from navexp.kernels import records as R


def trace_frames(trace_r, trace_o, chunk, dt):
    """Long-format trace frames of the traced episodes (rows up to each episode's end)."""
    robot_rows = []
    obstacle_rows = []
    for e in range(trace_r.shape[0]):
        valid = ~np.isnan(trace_r[e, :, R.T_X])
        steps = np.flatnonzero(valid)
        robot_rows.append(
            pd.DataFrame(
                {
                    "episode": e,
                    "step": steps,
                    "t": steps * dt,
                    "x": trace_r[e, steps, R.T_X],
                    "y": trace_r[e, steps, R.T_Y],
                    "theta": trace_r[e, steps, R.T_THETA],
                    "u": trace_r[e, steps, R.T_U],
                    "clearance": trace_r[e, steps, R.T_CLEARANCE],
                    "target_x": chunk.poses[e, R.S_TARGET_X],
                    "target_y": chunk.poses[e, R.S_TARGET_Y],
                }
            )
        )
        n_discs = chunk.crowd.counts[e, R.C_DISCS]
        xy = trace_o[e][steps][:, :n_discs]
        s_idx, o_idx = np.meshgrid(steps, np.arange(n_discs), indexing="ij")
        obstacle_rows.append(
            pd.DataFrame(
                {
                    "episode": e,
                    "step": s_idx.ravel(),
                    "t": s_idx.ravel() * dt,
                    "obstacle": o_idx.ravel(),
                    "x": xy[:, :, 0].ravel(),
                    "y": xy[:, :, 1].ravel(),
                    "vx": xy[:, :, 2].ravel(),
                    "vy": xy[:, :, 3].ravel(),
                    "radius": np.broadcast_to(
                        chunk.crowd.discs[e, :n_discs, R.D_RADIUS], s_idx.shape
                    ).ravel(),
                }
            )
        )
    return pd.concat(robot_rows, ignore_index=True), pd.concat(obstacle_rows, ignore_index=True)
