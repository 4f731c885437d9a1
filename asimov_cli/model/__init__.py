"""The robot model: joints, modes, alerts and robot state. Standard library and the codec only."""
