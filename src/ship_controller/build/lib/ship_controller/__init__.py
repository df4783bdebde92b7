"""Udwadia-Kalaba constraint force Q^c and uncertainty compensation Q^u, and the controller node."""
