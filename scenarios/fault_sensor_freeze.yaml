# A fault: the F/T sensor freezes at its last reading for 50 ms at t = 2 s (the controller cannot
# tell; it rides through on a stale force). Otherwise the tuned preset (base).
name: fault_sensor_freeze
base: tuned

sensor:
  dropout_start: 2.0
  dropout_duration: 0.05
  dropout_mode: freeze
