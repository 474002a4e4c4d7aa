"""A generated test corpus for freecover (shapes, placements, cases) and checks that share no code
with the planner's search: the Panda's kinematics and IK in numpy (independent), a ladder graph (ladder)."""
