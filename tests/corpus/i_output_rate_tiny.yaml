duration: 1.0
output_rate: 1.0e-9
