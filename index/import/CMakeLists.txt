# A source skeleton to the 16 joints, Y up: joint maps (built-in, files, detection), up axes, the
# mapped joints' extraction. No file reader and no assimp, so that posetreed can map a stream's
# raw joints with the importer's own rules (README "Live streams").
add_library(posetree_joint_maps
  src/joint_map.cpp
  src/joint_map_detect.cpp
  src/pose_normalizer.cpp
  src/raw_clip.cpp
)
target_include_directories(posetree_joint_maps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_joint_maps PUBLIC posetree_core)
posetree_warnings(posetree_joint_maps)

# Motion files to normalized pose sets: the BVH, ASF/AMC and scene (FBX, glTF, through assimp)
# readers, rest-pose retargeting, the importer.
add_library(posetree_import
  src/amc_reader.cpp
  src/asf_reader.cpp
  src/bvh_reader.cpp
  src/motion_importer.cpp
  src/rest_retarget.cpp
  src/rotation.cpp
  src/scene_reader.cpp
  src/scene_sampler.cpp
)
target_include_directories(posetree_import PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_import PUBLIC posetree_joint_maps posetree_core PRIVATE assimp::assimp)
posetree_warnings(posetree_import)
