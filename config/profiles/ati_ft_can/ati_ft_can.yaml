# ATI F/T CAN (the Net F/T's CAN OEM board, base identifier 0x7F): what a
# configuration needs for one sensor (docs/devices.md, "ATI F/T CAN"). Merge
# into its buses: and devices: (config/rig_cots.yaml uses it under the base),
# and list ati_ft_can.dbc under dbc:.
buses:
  - name: can0
    iface: can0
    bitrate: 1000000
    messages:
      ATI_FT_GAGES_A: 500            # one answer per poll
      ATI_FT_GAGES_B: 500
    transmit:
      # Read gage data (opcode 0, no data): the board answers with two frames.
      - {name: ati_poll, id: 0x7F0, data: [], every_ticks: 2}
devices:
  ft:
    - name: base_ft                  # the model's sensor it is
      gauges: [ATI_FT_GAGES_A.ATI_G0, ATI_FT_GAGES_B.ATI_G1, ATI_FT_GAGES_A.ATI_G2,
               ATI_FT_GAGES_B.ATI_G3, ATI_FT_GAGES_A.ATI_G4, ATI_FT_GAGES_B.ATI_G5]
      # The board's own calibration matrix (N, N m per count; opcode 2 reads it):
      # the identity stands in for it here.
      calibration:
        - [1, 0, 0, 0, 0, 0]
        - [0, 1, 0, 0, 0, 0]
        - [0, 0, 1, 0, 0, 0]
        - [0, 0, 0, 1, 0, 0]
        - [0, 0, 0, 0, 1, 0]
        - [0, 0, 0, 0, 0, 1]
      max_age_us: 4500               # two poll periods and a half at 1 kHz / 2
      status: ATI_FT_GAGES_A.ATI_STATUS
      fault_bits: 0x18FE             # the manual's critical bits
      saturation_margin: 30
