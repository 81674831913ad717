description: >
  Force steps for the detection latency on rig_cots (config/rig_cots.yaml), the
  reference rig's sites: on every link of the structure segment, the handle
  (which is the structure's too here: rig_cots has no handle sensor) and the
  tool, each
  pushed with every size in turn (on for hold_s, then off for gap_s) during
  the free motion of `motion`. Points and directions in the link frame, on
  and into the collision surface.
motion: ../scenarios/free_motion.yaml
sizes: [5, 10, 20, 50, 100]
hold_s: 0.15
gap_s: 0.35
start_s: 0.5
sites:
  - {name: link1, segment: base_ft, link: panda_link1, point: [0.09, 0.0, -0.19], direction: [-1.0, 0.3, 0.0]}
  - {name: link2, segment: base_ft, link: panda_link2, point: [0.09, 0.0, 0.0], direction: [-1.0, 0.3, 0.0]}
  - {name: upper_arm, segment: base_ft, link: panda_link3, point: [-0.09, 0.0, -0.15], direction: [1.0, 0.0, 0.15]}
  - {name: link4, segment: base_ft, link: panda_link4, point: [0.0, 0.0, 0.15], direction: [0.3, 0.0, -1.0]}
  - {name: forearm, segment: base_ft, link: panda_link5, point: [-0.09, 0.0, -0.26], direction: [1.0, 0.2, 0.0]}
  - {name: link7, segment: base_ft, link: panda_link7, point: [0.07, 0.0, 0.01], direction: [-1.0, 0.2, 0.0]}
  - {name: handle, segment: base_ft, link: ui_handle, point: [0.03, 0.0, 0.076], direction: [0.13, 0.0, -1.0]}
  - {name: tool, segment: ee_ft, link: panda_hand, point: [0.05, 0.02, 0.03], direction: [-1.0, 0.25, 0.0]}
