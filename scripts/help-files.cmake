# Writes, from the built binary's own --help, the two files that list rrcf's
# commands and flags, so neither can drift from the binary:
#   COMPLETION  the bash completion: TEMPLATE with @RRCF_COMPLETION_LISTS@ filled in
#   MAN_INCLUDE a help2man include file: a [COMMANDS] section, each command's flags
# cmake -DRRCF=path/to/rrcf -DTEMPLATE=... -DCOMPLETION=... -DMAN_INCLUDE=... -P help-files.cmake

function(help_of var)
  execute_process(COMMAND ${RRCF} ${ARGN} --help OUTPUT_VARIABLE text RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "help-files: '${RRCF} ${ARGN} --help' failed (${rc})")
  endif()
  # CLI11 prints argv[0] in the usage line: the build path is no part of the docs.
  string(REGEX REPLACE "Usage: [^ \n]*rrcf" "Usage: rrcf" text "${text}")
  set(${var} "\n${text}" PARENT_SCOPE)
endfunction()

# The flags of one help text, and those of them that take a value (a type such
# as TEXT or UINT:N follows the flag, one space after it).
function(flags_of text name)
  string(REGEX MATCHALL "\n  (-[a-zA-Z],)?--[a-z][-a-z]*( [A-Z])?" lines "${text}")
  set(flags "")
  set(valued "")
  foreach(line IN LISTS lines)
    string(REGEX MATCHALL "--?[a-zA-Z][-a-z]*" names "${line}")
    list(APPEND flags ${names})
    if(line MATCHES " [A-Z]$")
      list(APPEND valued ${names})
    endif()
  endforeach()
  list(JOIN flags " " flags)
  list(JOIN valued " " valued)
  set(lists "${lists}_rrcf_flags_${name}=\"${flags}\"\n_rrcf_valued_${name}=\"${valued}\"\n" PARENT_SCOPE)
endfunction()

# One help text as man(7) source: the description, then each flag as a tagged paragraph.
function(man_of text command)
  string(REGEX REPLACE "^\n([^\n]*)\n.*" "\\1" summary "${text}")
  string(REGEX REPLACE ".*\nUsage: ([^\n]*).*" "\\1" usage "${text}")
  string(REPLACE "-" "\\-" summary "${summary}")
  string(REGEX REPLACE ".*\nOptions:\n" "" options "${text}")
  string(REPLACE "\\" "\\e" options "${options}")
  string(REPLACE "-" "\\-" options "${options}")
  string(REGEX REPLACE "(^|\n)  (\\\\-[^\n]*[^ \n])  +([^ \n][^\n]*)" "\\1.TP\n\\\\fB\\2\\\\fR\n\\\\&\\3" options "${options}")
  string(REGEX REPLACE "(^|\n)  (\\\\-[^\n]*[^ \n])" "\\1.TP\n\\\\fB\\2\\\\fR" options "${options}")
  # Text lines start with \& so that none is read as a roff request.
  string(REGEX REPLACE "\n +" "\n\\\\&" options "${options}")
  string(REGEX REPLACE "\n+$" "" options "${options}")
  set(man "${man}.SS \"${usage}\"\n${summary}\n${options}\n" PARENT_SCOPE)
endfunction()

help_of(top)
string(REGEX REPLACE ".*\nSubcommands:\n" "\n" subcommands "${top}")
string(REGEX MATCHALL "\n  [a-z]+" commands "${subcommands}")
string(REGEX REPLACE "\n  " "" commands "${commands}")
if(NOT commands)
  message(FATAL_ERROR "help-files: no subcommands in '${RRCF} --help'")
endif()
list(JOIN commands " " words)
set(lists "_rrcf_commands=\"${words}\"\n")
string(REGEX REPLACE "\nSubcommands:\n.*" "" global "${top}")
flags_of("${global}" global)
set(man "[COMMANDS]\nThe flags of each command, as \\fBrrcf\\fR \\fICOMMAND\\fR \\fB\\-\\-help\\fR prints them.\n")
foreach(command IN LISTS commands)
  help_of(text ${command})
  flags_of("${text}" ${command})
  man_of("${text}" ${command})
endforeach()

set(RRCF_COMPLETION_LISTS "${lists}")
configure_file(${TEMPLATE} ${COMPLETION} @ONLY)
file(WRITE ${MAN_INCLUDE} "${man}")
