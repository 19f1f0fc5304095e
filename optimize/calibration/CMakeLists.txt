# rowflow_calibration: calibration against video-derived wave data (issue 7).
# So far the data layer (gridded elevation frames in NetCDF, CF conventions)
# the synthetic video of twin experiments, and the observation operator with
# its tangent.
pkg_check_modules(NETCDF REQUIRED IMPORTED_TARGET netcdf)

add_library(rowflow_calibration STATIC wave_frames.cc synthetic_video.cc observation_operator.cc
  wave_calibration.cc calibration_study.cc)
find_package(Ceres REQUIRED)
target_link_libraries(rowflow_calibration PUBLIC rowflow_adjoint PRIVATE PkgConfig::NETCDF Ceres::ceres)

rowflow_add_test(wave_frames_test wave_frames_test.cc unit)
target_link_libraries(wave_frames_test PRIVATE rowflow_calibration PkgConfig::NETCDF)

rowflow_add_test(synthetic_video_test synthetic_video_test.cc unit)
target_link_libraries(synthetic_video_test PRIVATE rowflow_calibration)

rowflow_add_test(observation_operator_test observation_operator_test.cc unit)
target_link_libraries(observation_operator_test PRIVATE rowflow_calibration rowflow_adjoint)

rowflow_add_test(wave_calibration_test wave_calibration_test.cc unit)
target_link_libraries(wave_calibration_test PRIVATE rowflow_calibration)
