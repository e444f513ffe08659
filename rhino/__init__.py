"""The Rhino XR-4 robot: config, kinematics, encoders, controllers, simulator.

Plain Python with numpy: nothing here imports textual or rich.
"""
