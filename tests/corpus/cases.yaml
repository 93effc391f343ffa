# The bad-input corpus (issue 15), walked by test_corpus.py: each case a command line over one
# small hostile or nonsense input. exit: the status (default 2); says: what the one error line
# must contain (the file, the field or what is wrong); keep: files that must not change;
# from_issue: one of the issue's own cases. {corpus}, {tmp}, {root}: see test_corpus.py.
- id: v_air_density_zero
  args:
  - check
  - '{corpus}/v_air_density_zero.yaml'
  says:
  - v_air_density_zero.yaml
  - aero.air_density
- id: v_base_loop
  args:
  - check
  - '{corpus}/v_base_loop.yaml'
  says:
  - v_base_loop.yaml
  - base
  - inheritance loop
- id: v_base_number
  args:
  - check
  - '{corpus}/v_base_number.yaml'
  says:
  - v_base_number.yaml
  - base
- id: v_bomb
  args:
  - check
  - '{corpus}/v_bomb.yaml'
  says:
  - v_bomb.yaml
  - line 2
  - alias bomb
  max_chars: 300
  from_issue: true
- id: v_brake_area_1e300
  args:
  - check
  - '{corpus}/v_brake_area_1e300.yaml'
  says:
  - v_brake_area_1e300.yaml
  - brakes.master_cylinder_area
- id: v_deep
  args:
  - check
  - '{corpus}/v_deep.yaml'
  says:
  - v_deep.yaml
  - line 2
  - nested deeper than 100
  from_issue: true
- id: v_dt_tiny
  args:
  - check
  - '{corpus}/v_dt_tiny.yaml'
  says:
  - v_dt_tiny.yaml
  - numerics.dt
- id: v_empty
  args:
  - check
  - '{corpus}/v_empty.yaml'
  says:
  - v_empty.yaml
  - must be a mapping
- id: v_haldex_friction_1e300
  args:
  - check
  - '{corpus}/v_haldex_friction_1e300.yaml'
  says:
  - v_haldex_friction_1e300.yaml
  - coupling.friction
- id: v_hydraulic_lag_tiny
  args:
  - check
  - '{corpus}/v_hydraulic_lag_tiny.yaml'
  says:
  - v_hydraulic_lag_tiny.yaml
  - coupling.hydraulic_lag
- id: v_inertia_1e300
  args:
  - check
  - '{corpus}/v_inertia_1e300.yaml'
  says:
  - v_inertia_1e300.yaml
  - driver.inertia[1]
- id: v_latin1
  args:
  - check
  - '{corpus}/v_latin1.yaml'
  says:
  - v_latin1.yaml
  - not UTF-8
  - line 3
  - offset 71
  from_issue: true
- id: v_lmuy_1e300
  args:
  - check
  - '{corpus}/v_lmuy_1e300.yaml'
  says:
  - v_lmuy_1e300.yaml
  - tires.scaling.LMUY
  from_issue: true
- id: v_mass_1e300
  args:
  - check
  - '{corpus}/v_mass_1e300.yaml'
  says:
  - v_mass_1e300.yaml
  - body.mass
  - must be <=
  from_issue: true
- id: v_mass_inf
  args:
  - check
  - '{corpus}/v_mass_inf.yaml'
  says:
  - v_mass_inf.yaml
  - body.mass
  - finite
- id: v_mass_long_text
  args:
  - check
  - '{corpus}/v_mass_long_text.yaml'
  says:
  - v_mass_long_text.yaml
  - body.mass
  - must be a number
  max_chars: 250
- id: v_mass_nan
  args:
  - check
  - '{corpus}/v_mass_nan.yaml'
  says:
  - v_mass_nan.yaml
  - body.mass
  - finite
- id: v_mass_negative
  args:
  - check
  - '{corpus}/v_mass_negative.yaml'
  says:
  - v_mass_negative.yaml
  - body.mass
- id: v_mass_text
  args:
  - check
  - '{corpus}/v_mass_text.yaml'
  says:
  - v_mass_text.yaml
  - body.mass
  - must be a number
- id: v_missing_base
  args:
  - check
  - '{corpus}/v_missing_base.yaml'
  says:
  - v_missing_base.yaml
  - base
  - no_such_base.yaml
  - file not found
  from_issue: true
- id: v_newline_key
  args:
  - check
  - '{corpus}/v_newline_key.yaml'
  says:
  - v_newline_key.yaml
  - body\nmass
  - unknown field
- id: v_not_mapping
  args:
  - check
  - '{corpus}/v_not_mapping.yaml'
  says:
  - v_not_mapping.yaml
  - must be a mapping
- id: v_nul_byte
  args:
  - check
  - '{corpus}/v_nul_byte.yaml'
  says:
  - v_nul_byte.yaml
  - line 2
  - '#x0000'
- id: v_ratio_tiny
  args:
  - check
  - '{corpus}/v_ratio_tiny.yaml'
  says:
  - v_ratio_tiny.yaml
  - gearbox.ratios[0]
- id: v_recursive_alias
  args:
  - check
  - '{corpus}/v_recursive_alias.yaml'
  says:
  - v_recursive_alias.yaml
  - line 2
  - inside itself
- id: v_rev_limit_1e9
  args:
  - check
  - '{corpus}/v_rev_limit_1e9.yaml'
  says:
  - v_rev_limit_1e9.yaml
  - engine.rev_limit
- id: v_roll_inertia_tiny
  args:
  - check
  - '{corpus}/v_roll_inertia_tiny.yaml'
  says:
  - v_roll_inertia_tiny.yaml
  - body.inertia[0]
  from_issue: true
- id: v_spin_inertia_tiny
  args:
  - check
  - '{corpus}/v_spin_inertia_tiny.yaml'
  says:
  - v_spin_inertia_tiny.yaml
  - front_corner.spin_inertia
- id: v_syntax
  args:
  - check
  - '{corpus}/v_syntax.yaml'
  says:
  - v_syntax.yaml
  - YAML syntax error
  - line 3
- id: v_tir_fnomin
  args:
  - check
  - '{corpus}/v_tir_fnomin.yaml'
  says:
  - tir_fnomin_1e300.tir
  - FNOMIN
- id: v_tir_bad_number
  args:
  - check
  - '{corpus}/v_tir_bad_number.yaml'
  says:
  - tir_bad_number.tir
  - PDX1
  - line 144
- id: v_tir_missing
  args:
  - check
  - '{corpus}/v_tir_missing.yaml'
  says:
  - v_tir_missing.yaml
  - tires.file
  - no_such_tire.tir
  - file not found
- id: v_tir_pdy1
  args:
  - check
  - '{corpus}/v_tir_pdy1.yaml'
  says:
  - tir_pdy1_1e300.tir
  - PDY1
  - 0.1..5
  from_issue: true
- id: v_torque_1e300
  args:
  - check
  - '{corpus}/v_torque_1e300.yaml'
  says:
  - v_torque_1e300.yaml
  - engine.full_throttle[1]
- id: v_unknown_section
  args:
  - check
  - '{corpus}/v_unknown_section.yaml'
  says:
  - v_unknown_section.yaml
  - bodyy
  - unknown field
- id: v_wheel_rate_1e300
  args:
  - check
  - '{corpus}/v_wheel_rate_1e300.yaml'
  says:
  - v_wheel_rate_1e300.yaml
  - suspension.front.wheel_rate
- id: v_wheelbase_1e9
  args:
  - check
  - '{corpus}/v_wheelbase_1e9.yaml'
  says:
  - v_wheelbase_1e9.yaml
  - geometry.wheelbase
- id: v_wheelbase_zero
  args:
  - check
  - '{corpus}/v_wheelbase_zero.yaml'
  says:
  - v_wheelbase_zero.yaml
  - geometry.wheelbase
- id: v_trail_mm
  args:
  - check
  - '{corpus}/v_trail_mm.yaml'
  says:
  - v_trail_mm.yaml
  - steering.mechanical_trail
- id: i_bomb
  args:
  - sim
  - --inputs
  - '{corpus}/i_bomb.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_bomb.yaml
  - alias bomb
  max_chars: 300
  from_issue: true
- id: i_duration_1e300
  args:
  - sim
  - --inputs
  - '{corpus}/i_duration_1e300.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_duration_1e300.yaml
  - duration
  from_issue: true
- id: i_duration_1e9
  args:
  - sim
  - --inputs
  - '{corpus}/i_duration_1e9.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_duration_1e9.yaml
  - duration
  from_issue: true
- id: i_empty_frame
  args:
  - sim
  - --inputs
  - '{corpus}/i_empty_frame.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_empty_frame.yaml
  - throttle[0]
- id: i_gear_9
  args:
  - sim
  - --inputs
  - '{corpus}/i_gear_9.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_gear_9.yaml
  - gear[0]
- id: i_latin1
  args:
  - sim
  - --inputs
  - '{corpus}/i_latin1.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_latin1.yaml
  - not UTF-8
  - line 2
- id: i_missing_duration
  args:
  - sim
  - --inputs
  - '{corpus}/i_missing_duration.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_missing_duration.yaml
  - duration
  - missing
- id: i_no_frames
  args:
  - sim
  - --inputs
  - '{corpus}/i_no_frames.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_no_frames.yaml
  - throttle
  - at least one
- id: i_not_mapping
  args:
  - sim
  - --inputs
  - '{corpus}/i_not_mapping.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_not_mapping.yaml
  - must be a mapping
- id: i_output_rate_tiny
  args:
  - sim
  - --inputs
  - '{corpus}/i_output_rate_tiny.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_output_rate_tiny.yaml
  - output_rate
  from_issue: true
- id: i_scalar_channel
  args:
  - sim
  - --inputs
  - '{corpus}/i_scalar_channel.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_scalar_channel.yaml
  - throttle
  - must be a list
- id: i_single_value_frame
  args:
  - sim
  - --inputs
  - '{corpus}/i_single_value_frame.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_single_value_frame.yaml
  - throttle[0]
  - must be a list
  from_issue: true
- id: i_start_speed_1e9
  args:
  - sim
  - --inputs
  - '{corpus}/i_start_speed_1e9.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_start_speed_1e9.yaml
  - start.speed
- id: i_three_value_frame
  args:
  - sim
  - --inputs
  - '{corpus}/i_three_value_frame.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_three_value_frame.yaml
  - throttle[0]
- id: i_throttle_2
  args:
  - sim
  - --inputs
  - '{corpus}/i_throttle_2.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_throttle_2.yaml
  - throttle[0]
- id: i_time_1e300
  args:
  - sim
  - --inputs
  - '{corpus}/i_time_1e300.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_time_1e300.yaml
  - throttle[0]
  - time
- id: i_times_decrease
  args:
  - sim
  - --inputs
  - '{corpus}/i_times_decrease.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - i_times_decrease.yaml
  - throttle
  - must not decrease
- id: c_cone_spacing_tiny
  args:
  - autopilot
  - --track
  - '{corpus}/c_cone_spacing_tiny.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - c_cone_spacing_tiny.yaml
  - cones.spacing
- id: c_deep
  args:
  - autopilot
  - --track
  - '{corpus}/c_deep.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - c_deep.yaml
  - line 5
  - nested deeper
- id: c_latin1
  args:
  - autopilot
  - --track
  - '{corpus}/c_latin1.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - c_latin1.yaml
  - not UTF-8
  - line 5
- id: c_length_1e300
  args:
  - autopilot
  - --track
  - '{corpus}/c_length_1e300.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - c_length_1e300.yaml
  - segments[0].straight.length
- id: c_length_total
  args:
  - autopilot
  - --track
  - '{corpus}/c_length_total.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - c_length_total.yaml
  - segments
  - at most 100000 m
- id: c_no_segments
  args:
  - autopilot
  - --track
  - '{corpus}/c_no_segments.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - c_no_segments.yaml
  - segments
- id: c_radius_1e9
  args:
  - autopilot
  - --track
  - '{corpus}/c_radius_1e9.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - c_radius_1e9.yaml
  - segments[0].turn_left.radius
  from_issue: true
- id: c_unknown_segment
  args:
  - autopilot
  - --track
  - '{corpus}/c_unknown_segment.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - c_unknown_segment.yaml
  - segments[0]
  - hairpin
- id: c_width_1e9
  args:
  - autopilot
  - --track
  - '{corpus}/c_width_1e9.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - c_width_1e9.yaml
  - road.width
- id: m_at_1e300
  args:
  - maneuver
  - '{corpus}/m_at_1e300.yaml'
  - --no-record
  says:
  - m_at_1e300.yaml
  - events[1].at
- id: m_bomb
  args:
  - maneuver
  - '{corpus}/m_bomb.yaml'
  - --no-record
  says:
  - m_bomb.yaml
  - alias bomb
  max_chars: 300
- id: m_hold_1e9
  args:
  - maneuver
  - '{corpus}/m_hold_1e9.yaml'
  - --no-record
  says:
  - m_hold_1e9.yaml
  - events[1].speed.hold
- id: m_latin1
  args:
  - maneuver
  - '{corpus}/m_latin1.yaml'
  - --no-record
  says:
  - m_latin1.yaml
  - not UTF-8
  - line 8
- id: m_max_time_1e300
  args:
  - maneuver
  - '{corpus}/m_max_time_1e300.yaml'
  - --no-record
  says:
  - m_max_time_1e300.yaml
  - max_time
- id: m_missing_base
  args:
  - maneuver
  - '{corpus}/m_missing_base.yaml'
  - --no-record
  says:
  - m_missing_base.yaml
  - base
  - no_such_maneuver.yaml
  - file not found
  from_issue: true
- id: m_no_end
  args:
  - maneuver
  - '{corpus}/m_no_end.yaml'
  - --no-record
  says:
  - m_no_end.yaml
  - events
  - 'end: true'
- id: m_steer_1e9
  args:
  - maneuver
  - '{corpus}/m_steer_1e9.yaml'
  - --no-record
  says:
  - m_steer_1e9.yaml
  - events[1].steer.to
- id: s_bomb
  args:
  - sweep
  - '{corpus}/s_bomb.yaml'
  - --no-plot
  - --out
  - '{tmp}/s.csv'
  says:
  - s_bomb.yaml
  - alias bomb
  max_chars: 300
- id: s_grid_product
  args:
  - sweep
  - '{corpus}/s_grid_product.yaml'
  - --no-plot
  - --out
  - '{tmp}/s.csv'
  says:
  - s_grid_product.yaml
  - grid
  - runs
- id: s_latin1
  args:
  - sweep
  - '{corpus}/s_latin1.yaml'
  - --no-plot
  - --out
  - '{tmp}/s.csv'
  says:
  - s_latin1.yaml
  - not UTF-8
  - line 6
- id: s_mean_1e300
  args:
  - sweep
  - '{corpus}/s_mean_1e300.yaml'
  - --no-plot
  - --out
  - '{tmp}/s.csv'
  says:
  - s_mean_1e300.yaml
  - parameters.body.mass.normal.mean
- id: s_num_huge
  args:
  - sweep
  - '{corpus}/s_num_huge.yaml'
  - --no-plot
  - --out
  - '{tmp}/s.csv'
  says:
  - s_num_huge.yaml
  - grid.body.mass.num
- id: s_samples_huge
  args:
  - sweep
  - '{corpus}/s_samples_huge.yaml'
  - --no-plot
  - --out
  - '{tmp}/s.csv'
  says:
  - s_samples_huge.yaml
  - samples
- id: s_table_without_sweep_json
  args:
  - sweep
  - '{corpus}/s_ok.yaml'
  - --no-plot
  - --out
  - '{tmp}/s.csv'
  says:
  - s.csv
  - s.csv.sweep.json
  - its rows are kept
  copy:
  - - '{corpus}/s_orphan_rows.csv'
    - '{tmp}/s.csv'
  keep:
  - '{tmp}/s.csv'
  from_issue: true
- id: can_bitrate_huge
  args:
  - autopilot
  - --controller
  - ytdc
  - --can
  - '{corpus}/can_bitrate_huge.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - can_bitrate_huge.yaml
  - bitrate
- id: can_latin1
  args:
  - autopilot
  - --controller
  - ytdc
  - --can
  - '{corpus}/can_latin1.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - can_latin1.yaml
  - not UTF-8
  - line 2
- id: v_named_pipe
  args:
  - check
  - '{tmp}/pipe.yaml'
  says:
  - pipe.yaml
  - named pipe
  fifo: pipe.yaml
  from_issue: true
- id: i_named_pipe
  args:
  - sim
  - --inputs
  - '{tmp}/pipe.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - pipe.yaml
  - named pipe
  fifo: pipe.yaml
- id: c_named_pipe
  args:
  - autopilot
  - --track
  - '{tmp}/pipe.yaml'
  - --laps
  - '1'
  - --no-record
  says:
  - pipe.yaml
  - named pipe
  fifo: pipe.yaml
- id: m_named_pipe
  args:
  - maneuver
  - '{tmp}/pipe.yaml'
  - --no-record
  says:
  - pipe.yaml
  - named pipe
  fifo: pipe.yaml
- id: v_name_too_long
  args:
  - check
  - '{tmp}/aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa.yaml'
  says:
  - aaaa
  - file name too long
  from_issue: true
- id: v_folder
  args:
  - check
  - '{tmp}'
  says:
  - is a folder
- id: v_device
  args:
  - check
  - /dev/null
  says:
  - /dev/null
  - character device
- id: i_name_too_long
  args:
  - sim
  - --inputs
  - '{tmp}/bbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbb.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - bbbb
  - file name too long
- id: c_name_too_long
  args:
  - autopilot
  - --track
  - cccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccc
  - --laps
  - '1'
  - --no-record
  says:
  - cccc
  - no such course
- id: drive_blind_unknown
  args:
  - drive
  - --blind
  - ytdc,nosuch
  - --no-wheel
  - --no-viewer
  - --no-sound
  - --no-record
  says:
  - --blind
  - nosuch
  from_issue: true
- id: sim_vehicle_mass_1e300
  args:
  - sim
  - --vehicle
  - '{corpus}/v_mass_1e300.yaml'
  - --no-record
  - --out
  - '{tmp}/o.csv'
  says:
  - v_mass_1e300.yaml
  - body.mass
- id: maneuver_vehicle_lmuy
  args:
  - maneuver
  - step_steer_left
  - --vehicle
  - '{corpus}/v_lmuy_1e300.yaml'
  - --no-record
  says:
  - v_lmuy_1e300.yaml
  - tires.scaling.LMUY
- id: events_vehicle_inertia
  args:
  - events
  - '{corpus}/v_roll_inertia_tiny.yaml'
  says:
  - v_roll_inertia_tiny.yaml
  - body.inertia[0]
- id: train_data_vehicle_pdy1
  args:
  - train-data
  - --vehicle
  - '{corpus}/v_tir_pdy1.yaml'
  - --out
  - '{tmp}/d.npz'
  says:
  - tir_pdy1_1e300.tir
  - PDY1
- id: replay_bad_vehicle
  args:
  - replay
  - '{tmp}/run/lap_01.mf4'
  - --vehicle
  - '{corpus}/v_latin1.yaml'
  says:
  - v_latin1.yaml
  - not UTF-8
  copy:
  - - '{root}/tests/data/golden_step.mf4'
    - '{tmp}/run/lap_01.mf4'
  keep:
  - '{tmp}/run/lap_01.mf4'
- id: compare_bad_track
  args:
  - compare
  - '{tmp}/run/lap_01.mf4'
  - --track
  - '{corpus}/c_radius_1e9.yaml'
  - --out
  - '{tmp}/cmp.html'
  says:
  - c_radius_1e9.yaml
  - radius
  copy:
  - - '{root}/tests/data/golden_step.mf4'
    - '{tmp}/run/lap_01.mf4'
  keep:
  - '{tmp}/run/lap_01.mf4'
- id: export_not_a_recording
  args:
  - export
  - '{corpus}/v_latin1.yaml'
  - --csv
  - '{tmp}/o.csv'
  says:
  - v_latin1.yaml
- id: info_not_a_recording
  args:
  - info
  - '{corpus}/v_deep.yaml'
  says:
  - v_deep.yaml
- id: r_named_pipe_lap
  args:
  - info
  - '{tmp}/lap_01.mf4'
  says:
  - lap_01.mf4
  - named pipe
  fifo: lap_01.mf4
- id: r_named_pipe_export
  args:
  - export
  - '{tmp}/lap_01.mf4'
  - --csv
  - '{tmp}/out.csv'
  says:
  - lap_01.mf4
  - named pipe
  fifo: lap_01.mf4
- id: r_folder_as_lap
  args:
  - replay
  - '{tmp}'
  says:
  - not a regular file
