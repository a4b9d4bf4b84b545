"""The paper's physical protocol on real hardware, or on a replay of a recorded session.

camera.py: frames from a RealSense, a recorded folder, or the pybullet camera;
arm.py: an arm behind a safety envelope (xArm, dry run, the simulated gripper);
calibration.py: hand-eye calibration with an ArUco / ChArUco board (Eq. 9's T_rc);
geometry.py: a pixel grasp -> a base-frame pose through any intrinsics and T_rc (Eq. 7-9);
bench.py: `semba robot bench`, the D/G/AD/AG protocol with a resumable trial log.
"""
