# Motion files to normalized pose sets: the BVH, ASF/AMC and scene (FBX, glTF, through assimp)
# readers, joint maps, up axes, rest-pose retargeting, the importer.
add_library(posetree_import
  src/amc_reader.cpp
  src/asf_reader.cpp
  src/bvh_reader.cpp
  src/joint_map.cpp
  src/joint_map_detect.cpp
  src/motion_importer.cpp
  src/pose_normalizer.cpp
  src/raw_clip.cpp
  src/rest_retarget.cpp
  src/rotation.cpp
  src/scene_reader.cpp
  src/scene_sampler.cpp
)
target_include_directories(posetree_import PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_import PUBLIC posetree_core PRIVATE assimp::assimp)
posetree_warnings(posetree_import)
