"""Every file format the app reads or writes: YAML loading and the typed objects built from each file."""
