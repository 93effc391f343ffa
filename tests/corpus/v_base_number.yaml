base: 5
