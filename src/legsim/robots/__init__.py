"""Robot descriptions: parameters, geometry and mass properties (numpy only)."""
