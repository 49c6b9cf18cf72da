"""Job spec -> validated model -> rendered Lua -> checked Lua."""
