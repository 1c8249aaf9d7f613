# The out-of-domain test world of split wild (docs/DATA.md): held-out combinations, never trained
# on. Half the scenes in bins, the rest on large tables, cameras 1.1-1.6 m away, noiseless and
# ToF-like depth only, the robot-base-like pedestal in every scene.
objects: [3, 10]
table_side: [1.2, 2.0]
bin_share: 0.5
bin_side: [0.3, 0.6]
pedestal_share: 1.0
pedestal_diameter: [0.12, 0.20]
pedestal_height: [0.3, 0.6]
wall_share: 0.3
large_box_share: 0.3
camera_distance: [1.1, 1.6]
camera_elevation_deg: [30, 90]
cameras: [d435_1280x720, d415_1280x720, azure_kinect_nfov]
sensors: [noiseless, tof]
no_color_share: 0.2
