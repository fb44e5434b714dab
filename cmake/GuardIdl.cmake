# cmake -DIN=<file.idl> -DOUT=<file.idl> -DNAME=<pkg/msg/Type> -P GuardIdl.cmake
# ROS 2 IDL supports only `#include` (no #ifndef), but fastddsgen runs the C preprocessor and
# fails on a type included twice. The build therefore generates from copies wrapped in include
# guards; the IDL in idl/ stays valid ROS 2 IDL.
file(READ "${IN}" content)
string(MAKE_C_IDENTIFIER "TRUSTFLY_IDL_GUARD_${NAME}" guard)
string(TOUPPER "${guard}" guard)
file(WRITE "${OUT}.tmp" "#ifndef ${guard}\n#define ${guard}\n${content}\n#endif  // ${guard}\n")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
