# config/cosserat.yaml mounted horizontally (test/ros/estimation_cosserat.test).
cosserat:
  gravity_x: -9.81
  gravity_z: 0.0
