# The simulated cell over the real protocols: `sram run --sim` and `sram devices --sim` start a
# simulated ABB EGM controller and a simulated ATI Net F/T on 127.0.0.1 with OS-chosen ports and
# fill in the two ports marked 0 below. Nothing is sent to any other address.
robot:
  driver: egm
  address: 127.0.0.1
  port: 0                 # filled in by --sim
  local_address: 127.0.0.1
  timeout_ms: 100
  cycle_ms: 4
  late_reply_ms: 2
  lag_cycles: 3           # simulated controller: tracking lag
  start_pose: [0, 0, 100, 1, 0, 0, 0]
force_sensor:
  driver: netft
  address: 127.0.0.1
  port: 0                 # filled in by --sim (a real sensor: 49152)
  http_port: 0            # filled in by --sim (a real sensor: 80), netftapi2.xml gives the counts
  local_address: 127.0.0.1
  timeout_ms: 2000        # the simulated peer shares a loaded machine with the loop
  rate_hz: 1000
  sensor_to_tool:
    rpy_deg: [0, 0, 0]
    offset_mm: [0, 0, 0]
camera:
  driver: sim
  file: ../cameras/overhead.yaml
safety:
  force_max_N: 30
  force_max_ms: 20
  contact_loss_ms: 200
  correction_max_mm: 20     # the paper job needs 15.8 mm at the far corner (measured, 2-lap sram run)
  correction_rate_mm_per_s: 20
  lost_max_per_s: 50
controller:
  rate_hz: 1000
