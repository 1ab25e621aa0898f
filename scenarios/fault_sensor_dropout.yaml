# A fault: the F/T sensor drops out (reads NaN) for 50 ms at t = 2 s. The controller holds the
# last finite reading and freezes its adaptation and force integral until the sensor is back
# (controller.sensor_fault: hold). Otherwise the tuned preset (scenarios/tuned.yaml).
name: fault_sensor_dropout

sensor:
  dropout_start: 2.0
  dropout_duration: 0.05
  dropout_mode: nan

controller:
  Lambda: [1.0, 1.0, 1.0, 1.0]
  K_D: [10.0, 10.0, 10.0, 10.0, 10.0]
  K_F: 3.0
  K_I: 100.0
  K_I_limit: 40.0
  neural:
    inputs: paper
    hidden: [15, 15, 15, 15, 9]
    seed: 0
    F_W: 20.0
    k_W: 0.1
  sensor_fault: hold
