# Parameters of every node of the mns_ros graph (REP 144 names, REP 103 units: radians,
# metres, seconds). `mns up`, `mns demo`, the tests and launch/mns.launch.py start each
# node with `--ros-args --params-file` this file. Parameters are read-only: a value out of
# its range stops the node at start-up with a message naming the parameter and the range.
#
# run_dir: the trained run the nodes load (a directory `mns train --out DIR` wrote);
# empty = the shipped run: runs/default of the source checkout, else the installed
# share/mns_ros/runs/default. `mns up --run DIR` overrides it for every node.
#
# Sections are keyed /**/NODE, so they apply in any namespace (mns up --namespace NS,
# ros2 launch mns_ros mns.launch.py namespace:=NS).

/**/arm_sim:
  ros__parameters:
    demonstrator: true          # the other agent in the scene (its grasps are observed)
    substeps: 40                # mj_step calls per control step (40 x 2 ms = 80 ms)
    real_time_factor: 1.0       # simulated s per wall s; 0 = as fast as possible
    start_paused: false         # true: advance only with ~/step
    lockstep: true              # during a grasp, step once the motor has answered the last state
    lockstep_timeout: 1.0       # s to wait for that answer before stepping without it

/**/cacla_motor:
  ros__parameters:
    run_dir: ""
    policy: ""                  # executive.npz or motor model dir; empty: the run's, else data/motor
    home_steps: 12              # control steps to bring the arm home before each grasp
    settle_steps: 1             # control steps the placed object settles
    hold: 1.0                   # s the object is held after the grasp (success criterion)
    seed: 0                     # placements of requests that name none
    place_object_service: arm_sim/place_object  # relative: in the graph's namespace
    service_timeout: 5.0        # s
    service_retry: 1.0          # s without an answer before PlaceObject is sent again

/**/camera:
  ros__parameters:
    run_dir: ""
    end_timeout: 3.0            # s to wait for a sequence's last keypoints after its END
    sequence_timeout: 10.0      # s without input after which a sequence with no END is abandoned
    max_steps: 400              # a sequence with more inputs is abandoned
    future_tolerance: 10.0      # s a stamp may run ahead of the clock; later ones are dropped

/**/f5:
  ros__parameters:
    area: F5                    # fixed by the graph (mns_ros/graph.py)
    run_dir: ""
    publish_activations: true   # SparseCode.activations = exp(-d) per unit
    activity_image: true        # f5/activity (mono8)
    image_scale: 8              # pixels per unit side
    end_timeout: 3.0
    sequence_timeout: 10.0      # s without input after which a sequence with no END is abandoned
    max_steps: 400              # a sequence with more inputs is abandoned
    future_tolerance: 10.0      # s a stamp may run ahead of the clock; later ones are dropped
    learning: false             # learn the map from the robot's own grasps (mns develop)
    from_scratch: true          # learning starts from random weights (seed), not the run's
    seed: 0
    develop_grasps: 300         # the development's length (its schedule is over it)
    replay: 100                 # sequences remembered to present again
    replay_per_grasp: 40        # of them presented per own grasp
    checkpoint_dir: ""          # where the learned model is written; empty: nowhere
    checkpoint_every: 25        # own grasps between checkpoints

/**/stsp:
  ros__parameters:
    area: STSp
    run_dir: ""
    publish_activations: true
    activity_image: true        # stsp/activity
    image_scale: 8
    end_timeout: 3.0
    sequence_timeout: 10.0      # s without input after which a sequence with no END is abandoned
    max_steps: 400              # a sequence with more inputs is abandoned
    future_tolerance: 10.0      # s a stamp may run ahead of the clock; later ones are dropped
    learning: false             # learn the map from the robot's own grasps (mns develop)
    from_scratch: true          # learning starts from random weights (seed), not the run's
    seed: 0
    develop_grasps: 300         # the development's length (its schedule is over it)
    replay: 100                 # sequences remembered to present again
    replay_per_grasp: 40        # of them presented per own grasp
    checkpoint_dir: ""          # where the learned model is written; empty: nowhere
    checkpoint_every: 25        # own grasps between checkpoints

/**/bal_pf:
  ros__parameters:
    run_dir: ""
    publish_activations: true   # x^B on f5/mirror, y^F on stsp/expected
    activity_image: true        # f5/mirror/activity
    image_scale: 8
    learning: false             # learn the net from the robot's own grasps (mns develop)
    from_scratch: true
    seed: 0
    develop_grasps: 300
    replay: 600                 # code pairs remembered
    epochs_per_grasp: 3         # replay batches presented per own grasp
    batch: 400                  # pairs per batch
    checkpoint_dir: ""
    checkpoint_every: 25

/**/stsa:
  ros__parameters:
    run_dir: ""
    recognize_from: both        # mirror, stsa or both (mns/recognition sources)
    publish_activations: true
    activity_image: true        # stsa/activity
    image_scale: 8
    event_wait: 2.0             # s a code may wait for its sequence's START
    learning: false             # learn STSa and the read-out from the robot's own grasps
    from_scratch: true
    seed: 0
    develop_grasps: 300
    checkpoint_dir: ""
    checkpoint_every: 25
