# trustfly::msgs: every IDL file under idl/ (trustfly_msgs and the standard ROS 2 messages),
# generated at build time. Nothing generated is committed.
include(TrustflyIdl)
file(GLOB_RECURSE TRUSTFLY_IDL_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*/msg/*.idl)
list(SORT TRUSTFLY_IDL_FILES)
trustfly_generate_idl(TARGET trustfly_msgs ROOT ${CMAKE_CURRENT_SOURCE_DIR} FILES ${TRUSTFLY_IDL_FILES})
add_library(trustfly::msgs ALIAS trustfly_msgs)
