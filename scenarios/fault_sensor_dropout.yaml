# A fault: the F/T sensor drops out (reads NaN) for 50 ms at t = 2 s. The controller holds the
# last finite reading and freezes its adaptation and force integral until the sensor is back
# (controller.sensor_fault: hold). Otherwise the tuned preset (scenarios/tuned.yaml).
name: fault_sensor_dropout
base: tuned

sensor:
  dropout_start: 2.0
  dropout_duration: 0.05
  dropout_mode: nan

controller:
  sensor_fault: hold
