# Robotous RFT40/60/80 on CAN: what a configuration needs for one sensor
# (docs/devices.md, "Robotous RFT"). Merge into its buses: and devices:
# (config/rig_cots.yaml uses it at the flange), and list robotous_rft.dbc.
buses:
  - name: can1
    iface: can1
    bitrate: 1000000
    messages:
      RFT_OUT_1: 1000                # the packet's two frames, at the sensor's output rate
      RFT_OUT_2: 1000
    packets:
      - {message: RFT_FT_PACKET, parts: [RFT_OUT_1, RFT_OUT_2], header: [0x0B]}
    transmit:
      # Start F/T data output; the sensor forgets it when powered off.
      - {name: rft_start, id: 0x64, data: [0x0B, 0, 0, 0, 0, 0, 0, 0], when: [start, reopen, silence],
         device: ee_ft, retry_ms: 100}
devices:
  ft:
    - name: ee_ft
      gauges: [RFT_FT_PACKET.RFT_FX, RFT_FT_PACKET.RFT_FY, RFT_FT_PACKET.RFT_FZ,
               RFT_FT_PACKET.RFT_TX, RFT_FT_PACKET.RFT_TY, RFT_FT_PACKET.RFT_TZ]
      calibration:                   # the DBC already scales to N and N m
        - [1, 0, 0, 0, 0, 0]
        - [0, 1, 0, 0, 0, 0]
        - [0, 0, 1, 0, 0, 0]
        - [0, 0, 0, 1, 0, 0]
        - [0, 0, 0, 0, 1, 0]
        - [0, 0, 0, 0, 0, 1]
      max_age_us: 2500
      status: RFT_FT_PACKET.RFT_OVERLOAD
      fault_bits: 0x3F               # an axis beyond its range
