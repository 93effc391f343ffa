"""The vehicle: typed parameters, their packing into flat arrays, and the compiled full-vehicle model."""
