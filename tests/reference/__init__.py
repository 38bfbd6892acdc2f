"""Independent reference calculations that the test suite compares the FMU against.

Nothing in this package uses the FMU or its C code: the formulations are deliberately different
(rigid constraints in a minimal coordinate set solved with scipy, and a closed-form planar case) so
that an agreement between them and the FMU's penalty-joint multibody model means something.

Modules:

- :mod:`tests.reference.macpherson`: rigid-constraint kinematics of one MacPherson front corner
  (``solve_corner``, ``sweep``, ``steer_pair``, ``constraint_residuals``, ``design_axle``), and of its
  two-link lower arm (``solve_two_link_corner``, ``two_link_sweep``, ``two_link_steering_axis``).
- :mod:`tests.reference.planar`: a front-view planar MacPherson with a closed-form camber
  (``planar_vehicle``, ``planar_camber``, ``planar_wheel_center``, ``planar_pose``).
"""
