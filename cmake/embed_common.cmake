# include()d by embed_files.cmake and embed_text.cmake: the part both share.
#
# legik_embed_files(DIR GLOB TYPE ROW ARRAYS_VAR TABLE_VAR) reads every DIR/GLOB file (not
# recursive, sorted by name) and sets ARRAYS_VAR to one `constexpr TYPE kFileN[]` array per file
# (its bytes and a trailing 0, which keeps an empty file's array legal and is not counted in its
# size) and TABLE_VAR to one line per file: ROW with @name@, @array@, @size@ and @sha1@ replaced.
function(legik_embed_files dir glob type row arrays_var table_var)
  file(GLOB files RELATIVE "${dir}" "${dir}/${glob}")
  list(SORT files)
  set(arrays "")
  set(table "")
  set(i 0)
  foreach(name IN LISTS files)
    file(READ "${dir}/${name}" hex HEX)
    file(SHA1 "${dir}/${name}" sha1)
    file(SIZE "${dir}/${name}" size)
    string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
    string(REGEX REPLACE "(0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,)" "\\1\n" bytes "${bytes}")
    string(APPEND arrays "constexpr ${type} kFile${i}[] = {\n${bytes}0};\n")
    set(array "kFile${i}")
    string(CONFIGURE "${row}" line @ONLY)
    string(APPEND table "${line}\n")
    math(EXPR i "${i} + 1")
  endforeach()
  set(${arrays_var} "${arrays}" PARENT_SCOPE)
  set(${table_var} "${table}" PARENT_SCOPE)
endfunction()
