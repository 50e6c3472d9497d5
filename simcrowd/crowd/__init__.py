"""The crowd model: the pymunk world, people, social forces and steering, walking and standing
groups, behaviours, the robot and the simulation loop that ties them together.
"""
