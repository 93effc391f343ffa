base: no_such_maneuver.yaml
