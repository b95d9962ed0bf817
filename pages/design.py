import dash
from dash import html

dash.register_page(__name__, path="/", name="Design")

layout = html.Div("The design page is being built.")
