# The varied world of the training set train_varied (docs/DATA.md, "World v2"). Ranges are
# [low, high]; shares are probabilities per scene. Every field is documented in model/data/world.py.
objects: [1, 10]
table_side: [0.5, 2.0]
table_thickness: [0.02, 0.06]
table_height: [0.6, 0.9]
drop_half: [0.1, 0.2]
bin_share: 0.3
bin_side: [0.25, 0.6]
bin_wall_height: [0.04, 0.25]
bin_wall_thickness: [0.005, 0.02]
wall_share: 0.3
shelf_share: 0.5
wall_distance: [0.1, 0.4]
pedestal_share: 0.35
pedestal_diameter: [0.10, 0.20]
pedestal_height: [0.15, 0.6]
large_box_share: 0.2
camera_distance: [0.3, 1.6]
camera_elevation_deg: [15, 90]
camera_roll_deg: [-180, 180]
cameras: [d435_1280x720, d435_640x480, d415_1280x720, d415_640x480, azure_kinect_nfov, random]
sensors: [noiseless, realsense, realsense, tof]
no_color_share: 0.2
textured_object_share: 0.3
