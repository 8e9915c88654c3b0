"""The reach-to-grasp benchmark: cube size from the first frames of a reach, across people."""
