# Parameters of cable-sim-node (node name cable_sim), as `ros2 launch cable_sim
# cable_sim.launch.py` passes them (`--ros-args --params-file config/cable_sim.yaml`).
# Every parameter is read once at start-up; the README's node section says what each does.
cable_sim:
  ros__parameters:
    scene: scenes/paper_robot.toml      # relative to the working folder; the launch file
                                        # passes the installed copy
    set: [""]                           # scene overrides, as cable-sim --set ([""]: none)
    joint_names: [""]                   # robot_name:scene_name pairs; [""] for none
    frame_id: world                     # frame of every output's coordinates
    publish_rate: 20.0                  # Hz, at most
    max_gap: 0.5                        # s: longer gaps restart the cable (damage kept)
    acceleration_limit: 0.0             # rad/s^2 beyond which a sample is rejected (0: none)
    strain_scale: 0.0                   # strain drawn fully red/blue (0: the largest so far)
    state_file: ""                      # e.g. /var/lib/cable_sim/robot1.json
    save_period: 60.0                   # s between state saves
    warn_life_h: 1000.0                 # remaining life below which /diagnostics warns, h
    error_life_h: 100.0                 # ... and errors, h
    record: ""                          # bag folder to record to ("" for none)
    robot_description: ""               # URDF text; replaces the scene's robot.urdf
