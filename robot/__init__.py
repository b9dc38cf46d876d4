"""Robot library: transforms, serial-arm kinematics, inverse kinematics, calibration.

Depends on numpy (and, optionally, numba: see "Speed" below).  One flat
namespace re-exports the public names of the modules, each of which also has
its own ``__all__``:

* :mod:`robot.transforms` -- rotations, transforms, RPY, quaternions;
* :mod:`robot.kinematics` -- :class:`Link`, :class:`SerialArm` (``fkine``,
  ``jacob0``, ``ikine`` ...), pose helpers;
* :mod:`robot.arms` -- the reference arms: ``scara``, ``hp6``, ``mh12``, ``puma560``;
* :mod:`robot.ik` -- closed-form and Levenberg-Marquardt inverse kinematics,
  for one pose or a stack (:mod:`robot.ik_batch` keeps the name of the stack
  entry point, :func:`~robot.ik.closed.solve_batch`);
* :mod:`robot.calibration` -- distance-error model kinematic calibration;
* :mod:`robot.errors` -- the exception hierarchy (each error also subclasses
  its builtin: :class:`~robot.errors.ArgumentError` is a ``ValueError``).

Speed: ``fkine``/``jacob0`` of stacks, the closed forms (one pose or a stack)
and ``ikine_LM`` (one pose or a stack) run in compiled kernels
(:mod:`robot._kernels`, :mod:`robot._ik_kernels`) when numba is installed -- it is a dependency of the
project, imported only when a kernel is first used.  Without it (or with
``ROBOT_NUMBA=0``) the same functions fall back to numpy and plain Python
with the same results, only slower; see :mod:`robot._jit`.

Inside the package imports point one way (``tests/test_shape_robot.py``
checks it): no module imports one that imports it back, and nothing imports
``cpn`` or ``analysis``.

>>> import numpy as np
>>> import robot
>>> arm = robot.hp6()
>>> q0 = np.radians(robot.HP6_MASTERING_DEG)
>>> q = arm.ikine(arm.fkine(q0), q0=q0)
>>> (np.degrees(q).round(6) + 0.0).tolist()
[0.0, -90.0, 0.0, 0.0, -90.0, 0.0]
"""

from __future__ import annotations

from . import arms, calibration, errors, ik, ik_batch, kinematics, transforms
from .arms import HP6_MASTERING_DEG, hp6, mh12, puma560, scara
from .calibration import (
    CalibrationResult,
    identifiable,
    identification_jacobian,
    identify,
    pair_distances,
    parameter_names,
    parameter_values,
    perturb,
    positioning_error,
    random_pairs,
    simulate_measurements,
)
from .errors import (
    ArgumentError,
    ArgumentTypeError,
    CalibrationError,
    CalibrationWarning,
    JointLimitError,
    PmacError,
    RobotError,
    TeachFileError,
    TrajectoryError,
    UnreachableError,
)
from .ik import ScaraSolver, SphericalWristSolver, closed_form_solver, ikine, ikine_all, ikine_LM
from .kinematics import CONVENTIONS, Link, SerialArm, pose_to_xyzrpy, xyzrpy_to_pose
from .transforms import (
    angle_error,
    check_matrix,
    check_quaternion,
    check_transform,
    q2r,
    qconj,
    qmul,
    r2q,
    r2t,
    rotx,
    roty,
    rotz,
    rpy2r,
    rpy2tr,
    slerp,
    t2r,
    tr2rpy,
    transl,
    trinv,
    trnorm,
    trotx,
    troty,
    trotz,
)

# planning, teach/replay and the software PMAC
from . import pmac, teach
from .jointpath import JointPath, LimitReport, LimitViolation, cartesian_to_joint, check_joint_limits
from .lookahead import SpeedPlan, corner_speeds, lookahead, plan_polyline
from .path import (
    CARTESIAN_PERIOD,
    MAX_STEP,
    CartesianPath,
    Circle,
    arc_path,
    circle_through,
    distance_to_segment,
    line_path,
    polyline_path,
)
from .pmac import Card, PComm32, open_pmac_device
from .teach import TeachProgram
from .trajectory import (
    JOINT_PERIOD,
    JointTrajectory,
    TrapezoidalProfile,
    concatenate,
    hold,
    jtraj,
    lspb,
    trapezoidal,
)

__all__ = [
    # planning (robot.path, robot.trajectory, robot.lookahead, robot.jointpath)
    "CARTESIAN_PERIOD", "MAX_STEP", "CartesianPath", "Circle", "arc_path", "circle_through",
    "distance_to_segment", "line_path", "polyline_path", "JOINT_PERIOD", "JointTrajectory",
    "TrapezoidalProfile", "concatenate", "hold", "jtraj", "lspb", "trapezoidal", "SpeedPlan",
    "corner_speeds", "lookahead", "plan_polyline", "JointPath", "LimitReport", "LimitViolation",
    "cartesian_to_joint", "check_joint_limits",
    # teach/replay and the software PMAC
    "teach", "TeachProgram", "pmac", "Card", "PComm32", "open_pmac_device",
    # modules
    "arms",
    "calibration",
    "errors",
    "ik",
    "ik_batch",
    "kinematics",
    "transforms",
    # transforms
    "angle_error",
    "check_matrix",
    "check_quaternion",
    "check_transform",
    "q2r",
    "qconj",
    "qmul",
    "r2q",
    "r2t",
    "rotx",
    "roty",
    "rotz",
    "rpy2r",
    "rpy2tr",
    "slerp",
    "t2r",
    "tr2rpy",
    "transl",
    "trinv",
    "trnorm",
    "trotx",
    "troty",
    "trotz",
    # kinematics
    "CONVENTIONS",
    "Link",
    "SerialArm",
    "pose_to_xyzrpy",
    "xyzrpy_to_pose",
    # arms
    "HP6_MASTERING_DEG",
    "hp6",
    "mh12",
    "puma560",
    "scara",
    # inverse kinematics
    "ScaraSolver",
    "SphericalWristSolver",
    "closed_form_solver",
    "ikine",
    "ikine_all",
    "ikine_LM",
    # calibration
    "CalibrationResult",
    "identifiable",
    "identification_jacobian",
    "identify",
    "pair_distances",
    "parameter_names",
    "parameter_values",
    "perturb",
    "positioning_error",
    "random_pairs",
    "simulate_measurements",
    # errors
    "ArgumentError",
    "ArgumentTypeError",
    "CalibrationError",
    "CalibrationWarning",
    "JointLimitError",
    "PmacError",
    "RobotError",
    "TeachFileError",
    "TrajectoryError",
    "UnreachableError",
]
