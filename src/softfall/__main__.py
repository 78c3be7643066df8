from .cli import softfall_command

softfall_command()
