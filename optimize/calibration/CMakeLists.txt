# rowflow_calibration: calibration against video-derived wave data (issue 7).
# So far the data layer (gridded elevation frames in NetCDF, CF conventions)
# and the synthetic video of twin experiments (the observation operator).
pkg_check_modules(NETCDF REQUIRED IMPORTED_TARGET netcdf)

add_library(rowflow_calibration STATIC wave_frames.cc synthetic_video.cc)
target_link_libraries(rowflow_calibration PUBLIC rowflow_solver PRIVATE PkgConfig::NETCDF)

rowflow_add_test(wave_frames_test wave_frames_test.cc unit)
target_link_libraries(wave_frames_test PRIVATE rowflow_calibration PkgConfig::NETCDF)

rowflow_add_test(synthetic_video_test synthetic_video_test.cc unit)
target_link_libraries(synthetic_video_test PRIVATE rowflow_calibration)
