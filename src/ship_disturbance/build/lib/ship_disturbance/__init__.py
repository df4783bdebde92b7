"""Wind, Morison wave and (through the plant) current loads on the catamaran, and their node."""
